"""`telesim-gui screenshots DIR`: the README's pictures, each scene opened for real (a running
pipeline, a renderer process, a study journal, a recording) in user folders of its own, waited
on until it is really drawn, then grabbed to a PNG. runner.py runs the scenes; scene_kit.py is
what they share (waiting, sizing, grabbing); one module per scene.
"""
