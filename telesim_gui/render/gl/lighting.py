"""How the twin is lit: a key light and a fill light that follow the camera, and a sky term.

Lights tied to the camera keep the side of the robot the user looks at lit from any orbit,
which reads better on a teleoperation screen than a fixed sun that leaves the arm in shadow.
Lambert plus a little Blinn highlight: no shadows, which are what made the EGL plugin slow.
"""

from __future__ import annotations

import numpy as np

BACKGROUND = (0.78, 0.82, 0.88)  # a pale sky, as the EGL plugin's
KEY_IN_CAMERA = (-0.45, 0.65, 0.6)  # from the viewer's upper left (right, up, back)
FILL_IN_CAMERA = (0.7, -0.1, 0.45)  # from the lower right, weaker

VERTEX_SHADER = """
#version 330
uniform mat4 view_proj;
uniform mat4 model;
in vec3 in_position;
in vec3 in_normal;
out vec3 world_normal;
out vec3 world_position;
void main() {
    vec4 world = model * vec4(in_position, 1.0);
    world_position = world.xyz;
    world_normal = mat3(model) * in_normal;  // model matrices are rigid: no inverse transpose
    gl_Position = view_proj * world;
}
"""

FRAGMENT_SHADER = """
#version 330
uniform vec4 colour;
uniform vec3 key_direction;
uniform vec3 fill_direction;
uniform vec3 eye;
in vec3 world_normal;
in vec3 world_position;
out vec4 fragment;
void main() {
    vec3 n = normalize(world_normal);
    float key = max(dot(n, key_direction), 0.0);
    float fill = max(dot(n, fill_direction), 0.0);
    float sky = 0.5 + 0.5 * n.z;
    vec3 half_way = normalize(key_direction + normalize(eye - world_position));
    float shine = key > 0.0 ? pow(max(dot(n, half_way), 0.0), 32.0) : 0.0;
    vec3 lit = colour.rgb * (0.22 + 0.12 * sky + 0.62 * key + 0.22 * fill) + vec3(0.12 * shine);
    fragment = vec4(min(lit, vec3(1.0)), colour.a);
}
"""


def lights_for(view: np.ndarray) -> dict[str, tuple[float, ...]]:
    """The shader's light uniforms for this 4x4 view matrix (world to camera)."""
    rotation = view[:3, :3]  # rows: the camera's right, up and back axes in world coordinates
    eye = -rotation.T @ view[:3, 3]

    def world(direction) -> tuple[float, ...]:
        d = rotation.T @ np.asarray(direction, float)
        return tuple(float(c) for c in d / np.linalg.norm(d))

    return {"key_direction": world(KEY_IN_CAMERA), "fill_direction": world(FILL_IN_CAMERA),
            "eye": tuple(float(c) for c in eye)}
