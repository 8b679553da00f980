#!/usr/bin/env bash
# Install the one-folder bundle for the current user, with a menu entry; no root needed.
#   installer/linux/install.sh [BUNDLE_DIR]   (default: dist/telesim-gui, as `make bundle` makes it)
#   installer/linux/install.sh --uninstall
set -euo pipefail

HERE="$(cd "$(dirname "$0")" && pwd)"
DATA="${XDG_DATA_HOME:-$HOME/.local/share}"
APP_DIR="$HOME/.local/opt/telesim-gui"
DESKTOP="$DATA/applications/telesim-gui.desktop"
ICON_SVG="$DATA/icons/hicolor/scalable/apps/telesim-gui.svg"
ICON_PNG="$DATA/icons/hicolor/256x256/apps/telesim-gui.png"

refresh_menus() {  # both are optional: menus pick the entry up on their own, only later
  command -v update-desktop-database >/dev/null && update-desktop-database -q "$DATA/applications" || true
  command -v gtk-update-icon-cache >/dev/null && gtk-update-icon-cache -q -t "$DATA/icons/hicolor" || true
}

if [ "${1:-}" = "--uninstall" ]; then
  # Only what install.sh wrote; the user's profiles, studies and caches stay.
  rm -f "$DESKTOP" "$ICON_SVG" "$ICON_PNG"
  if [ -x "$APP_DIR/telesim-gui" ]; then rm -rf "$APP_DIR"; fi
  refresh_menus
  echo "removed $APP_DIR and its menu entry"
  exit 0
fi

BUNDLE="${1:-$HERE/../../dist/telesim-gui}"
if [ ! -x "$BUNDLE/telesim-gui" ]; then
  echo "no bundle at $BUNDLE (build it with \`make bundle\`)" >&2
  exit 2
fi
BUNDLE="$(cd "$BUNDLE" && pwd)"

# Copy beside the old one, then swap: a failed copy leaves the installed version as it was.
mkdir -p "$(dirname "$APP_DIR")"
rm -rf "$APP_DIR.new"
cp -a "$BUNDLE" "$APP_DIR.new"
rm -rf "$APP_DIR"
mv "$APP_DIR.new" "$APP_DIR"

mkdir -p "$(dirname "$DESKTOP")" "$(dirname "$ICON_SVG")" "$(dirname "$ICON_PNG")"
install -m 644 "$HERE/telesim-gui.svg" "$ICON_SVG"
install -m 644 "$HERE/telesim-gui.png" "$ICON_PNG"
sed -e "s|^Exec=.*|Exec=\"$APP_DIR/telesim-gui\"|" -e "s|^TryExec=.*|TryExec=$APP_DIR/telesim-gui|" \
  -e "/^# install.sh/d" "$HERE/telesim-gui.desktop" > "$DESKTOP"
chmod 644 "$DESKTOP"
refresh_menus
echo "installed $APP_DIR; menu entry $DESKTOP"
echo "from a terminal: $APP_DIR/telesim-gui (add $APP_DIR to PATH for \`telesim-gui robots\` etc.)"
if [ "$(id -u)" != 0 ] && [ "$(ulimit -r)" = 0 ]; then
  # Optional, needs root once: without it the motion loop runs at ordinary priority.
  echo "for real-time priority of the motion loop, see $HERE/telesim-realtime.conf"
fi
