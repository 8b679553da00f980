"""The PyBullet world drawn with moderngl: one vertex buffer per shape, poses read every frame.

Opaque shapes of one link in one colour are drawn as one merged vertex array (gl/batches.py):
the overlays' lines are ~180 small boxes, and a draw call each was a third of a frame.

PyBullet stays the one description of the scene. Every frame reads each body's link frames and
visual shape data (0.6 ms for Baxter with all overlays), so colour changes, hidden overlays
(alpha 0) and moved bodies show without any message; a body added later (an overlay, the ghost
robot) is picked up when the body count changes. Shapes are drawn opaque first, then the
translucent ones back to front with blending, as the EGL plugin does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from telesim_gui.core.twin.bullet import p
from telesim_gui.render.gl.batches import ShapeBatches
from telesim_gui.render.gl.context import create_context, gl_name
from telesim_gui.render.gl.lighting import BACKGROUND, FRAGMENT_SHADER, VERTEX_SHADER, lights_for
from telesim_gui.render.gl.meshes import ROBOT_TRIANGLE_BUDGET, TriangleMesh, load_body_meshes
from telesim_gui.render.gl.poses import pose_matrices
from telesim_gui.render.gl.primitives import tessellate

MAX_TARGETS = 4  # framebuffers kept, one per image size (main view, second view, a resize)


@dataclass
class _Shape:
    index: int  # in the body's getVisualShapeData list, where its colour is read each frame
    link: int  # -1: the base
    key: tuple  # what its vertex buffer is made from
    local: np.ndarray  # 4x4, the shape's frame in its link's frame


@dataclass
class _Body:
    id: int
    base_from_inertial: np.ndarray  # 4x4: getBasePositionAndOrientation gives the inertial frame
    shapes: list[_Shape]
    signature: tuple  # the visual shape data that decided the shapes, minus colours
    mesh_triangles: int  # as drawn
    source_triangles: int  # as modelled


def _signature(data) -> tuple:
    """What a body's shapes are made of; if it changes, the body's draw list is rebuilt."""
    return tuple(s[1:7] for s in data)


def _release_array(vao) -> None:
    vao.release()
    for buffer in vao.extra:
        buffer.release()


class GLScene:
    """Draws the world of PyBullet client `cid`. MeshUnavailable or a moderngl error if it cannot."""

    def __init__(self, cid: int, budget: int = ROBOT_TRIANGLE_BUDGET):
        self.cid, self.budget = cid, budget
        self.ctx = create_context()
        info = self.ctx.info
        self.gl_name = gl_name(info["GL_VENDOR"], info["GL_RENDERER"])
        self.program = self.ctx.program(vertex_shader=VERTEX_SHADER, fragment_shader=FRAGMENT_SHADER)
        self.buffers: dict[tuple, object] = {}  # shape key -> vertex array (shared by bodies)
        self.meshes: dict[tuple, TriangleMesh] = {}  # shape key -> its triangles, for batches
        self.triangles: dict[tuple, int] = {}
        self.batches = ShapeBatches(self._vertex_array, _release_array)
        self.targets: dict[tuple[int, int], object] = {}
        self.bodies: dict[int, _Body] = {}
        self.body_count = -1
        self._sync_bodies()

    @property
    def mesh_triangles(self) -> int:
        """Triangles of every mesh shape drawn (the robot's, and the ghost's once shown)."""
        return sum(b.mesh_triangles for b in self.bodies.values())

    def describe(self) -> str:
        """One line for the status bar."""
        drawn = self.mesh_triangles
        source = sum(b.source_triangles for b in self.bodies.values())
        k = f"{drawn / 1000:.0f}k"
        if drawn < source:
            meshes = f"meshes decimated to {k} triangles (of {source / 1000:.0f}k)"
        else:
            meshes = f"full meshes, {k} triangles"
        return f"OpenGL ({self.gl_name}), {meshes}"

    # --- the scene's contents ------------------------------------------------------------------
    def _sync_bodies(self) -> None:
        count = p.getNumBodies(physicsClientId=self.cid)
        if count == self.body_count:
            return
        ids = [p.getBodyUniqueId(i, physicsClientId=self.cid) for i in range(count)]
        for gone in set(self.bodies) - set(ids):
            del self.bodies[gone]
            self.batches.forget(gone)
        for body in ids:
            if body not in self.bodies:
                self._add_body(body, p.getVisualShapeData(body, physicsClientId=self.cid))
        self.body_count = count

    def _add_body(self, body: int, data) -> None:
        self.batches.forget(body)  # (built again: its merged arrays may hold shapes now gone)
        meshes = [s[4].decode() for s in data if s[2] == p.GEOM_MESH and s[4]]
        loaded = load_body_meshes(meshes, self.budget) if meshes else None
        shapes = []
        for index, s in enumerate(data):
            link, geom, dims, name = s[1], s[2], tuple(float(d) for d in s[3]), s[4].decode()
            key = (geom, tuple(round(d, 6) for d in dims), name)
            if key not in self.buffers:
                mesh = (loaded.meshes[name].scaled(dims) if geom == p.GEOM_MESH and name
                        else self._primitive(geom, dims))
                if mesh is None:
                    continue  # a plane, or a mesh given as vertices: nothing in the twin uses them
                self._upload(key, mesh)
            local = pose_matrices(np.array([s[5]]), np.array([s[6]]))[0]
            shapes.append(_Shape(index, link, key, local))
        drawn = sum(self.triangles[shape.key] for shape in shapes if shape.key[0] == p.GEOM_MESH)
        info = p.getDynamicsInfo(body, -1, physicsClientId=self.cid)
        inertial = pose_matrices(np.array([info[3]]), np.array([info[4]]))[0]
        self.bodies[body] = _Body(body, np.linalg.inv(inertial), shapes, _signature(data),
                                  drawn, loaded.source_triangles if loaded else 0)
        self._move_fixed_to_base(self.bodies[body])

    def _move_fixed_to_base(self, body: _Body) -> None:
        """Shapes of links fixed to the base (an overlay's parts, a flange) are given in the
        base's frame, so they batch with the base's shapes and need no link frame each frame."""
        fixed: set[int] = set()
        for joint in range(p.getNumJoints(body.id, physicsClientId=self.cid)):  # parents come first
            info = p.getJointInfo(body.id, joint, physicsClientId=self.cid)
            if info[2] == p.JOINT_FIXED and (info[16] == -1 or info[16] in fixed):
                fixed.add(joint)  # (a link's index is its joint's)
        moved = [shape for shape in body.shapes if shape.link in fixed]
        if not moved:
            return
        frames = self._link_frames(body, {shape.link for shape in moved})
        to_base = np.linalg.inv(frames[-1])
        for shape in moved:
            shape.local = to_base @ frames[shape.link] @ shape.local
            shape.link = -1

    @staticmethod
    def _primitive(geom: int, dims) -> TriangleMesh | None:
        mesh = tessellate(geom, dims)
        return None if mesh is None else TriangleMesh.from_trimesh(mesh)

    def _upload(self, key: tuple, mesh: TriangleMesh) -> None:
        self.buffers[key] = self._vertex_array(mesh)
        self.meshes[key] = mesh
        self.triangles[key] = mesh.triangles

    def _vertex_array(self, mesh: TriangleMesh):
        interleaved = np.hstack([mesh.vertices, mesh.normals]).astype("f4")
        vbo = self.ctx.buffer(interleaved.tobytes())
        ibo = self.ctx.buffer(mesh.faces.astype("u4").tobytes())
        vao = self.ctx.vertex_array(
            self.program, [(vbo, "3f 3f", "in_position", "in_normal")], ibo, index_element_size=4)
        vao.extra = (vbo, ibo)  # released with it (a merged batch can be dropped)
        return vao

    # --- a frame -------------------------------------------------------------------------------
    def _draw_list(self) -> list[tuple[np.ndarray, tuple, object]]:
        """(model matrix, rgba, vertex array) of every shape that shows, from this moment's poses."""
        self._sync_bodies()
        items = []
        for body in list(self.bodies.values()):
            data = p.getVisualShapeData(body.id, physicsClientId=self.cid)
            if _signature(data) != body.signature:
                self._add_body(body.id, data)  # a shape changed its geometry: build it again
                body = self.bodies[body.id]
            visible = [(shape, data[shape.index][7]) for shape in body.shapes if data[shape.index][7][3] > 0.0]
            if not visible:
                continue  # hidden overlays: no pose to read
            frames = self._link_frames(body, {shape.link for shape, _ in visible})
            groups: dict[tuple, list[_Shape]] = {}
            for shape, rgba in visible:
                if rgba[3] < 1.0:  # translucent: drawn alone, to be sorted back to front
                    items.append((frames[shape.link] @ shape.local, rgba, self.buffers[shape.key]))
                else:
                    groups.setdefault((shape.link, tuple(rgba)), []).append(shape)
            for (link, rgba), shapes in groups.items():
                if len(shapes) == 1:
                    items.append((frames[link] @ shapes[0].local, rgba, self.buffers[shapes[0].key]))
                else:
                    parts = [(shape.index, self.meshes[shape.key], shape.local) for shape in shapes]
                    items.append((frames[link], rgba, self.batches.array(body.id, link, rgba, parts)))
        return items

    def _link_frames(self, body: _Body, links: set[int]) -> dict[int, np.ndarray]:
        pos, orn = p.getBasePositionAndOrientation(body.id, physicsClientId=self.cid)
        frames = {-1: pose_matrices(np.array([pos]), np.array([orn]))[0] @ body.base_from_inertial}
        wanted = sorted(link for link in links if link >= 0)
        if wanted:
            # [4:6] is the link's own (URDF) frame, which visual frames are given in; [0:2]
            # would be its centre of mass.
            states = p.getLinkStates(body.id, wanted, computeForwardKinematics=1, physicsClientId=self.cid)
            matrices = pose_matrices(np.array([s[4] for s in states]), np.array([s[5] for s in states]))
            frames.update(zip(wanted, matrices, strict=True))
        return frames

    def _target(self, width: int, height: int):
        if (width, height) not in self.targets:
            while len(self.targets) >= MAX_TARGETS:
                self.targets.pop(next(iter(self.targets))).release()
            self.targets[(width, height)] = self.ctx.framebuffer(
                self.ctx.renderbuffer((width, height), 4), self.ctx.depth_renderbuffer((width, height)))
        return self.targets[(width, height)]

    def render(self, view_matrix, projection_matrix, width: int, height: int) -> np.ndarray:
        """The picture as an HxWx3 uint8 array, top row first as getCameraImage gives it.

        RGB, not RGBA: the frame ring and the window keep three channels, and dropping the fourth
        from a flipped RGBA copy cost 1.5 ms a frame (a contiguous flip of RGB: 0.03 ms).

        The matrices are PyBullet's (16 floats, column-major), e.g. CameraView.view_matrix().
        """
        import moderngl

        view = np.asarray(view_matrix, np.float64).reshape(4, 4, order="F")
        proj = np.asarray(projection_matrix, np.float64).reshape(4, 4, order="F")
        items = self._draw_list()
        target = self._target(width, height)
        target.use()
        ctx = self.ctx
        ctx.clear(*BACKGROUND, 1.0)
        ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.disable(moderngl.BLEND)
        ctx.depth_mask = True
        self.program["view_proj"].write((proj @ view).T.astype("f4").tobytes())
        for name, value in lights_for(view).items():
            self.program[name].value = value
        depth = {id(item): (view @ item[0][:, 3])[2] for item in items}  # view z: more negative is further
        # Near to far, so the depth test spares llvmpipe the shading of hidden floor and table.
        opaque = sorted((item for item in items if item[1][3] >= 1.0), key=lambda item: -depth[id(item)])
        # Far to near, so a translucent shape blends over those behind it.
        see_through = sorted((item for item in items if item[1][3] < 1.0), key=lambda item: depth[id(item)])
        self._draw(opaque)
        if see_through:
            ctx.enable(moderngl.BLEND)
            # The colour blends; alpha stays 1 so the picture stays opaque where it is shown.
            ctx.blend_func = (moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA, moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA)
            ctx.depth_mask = False  # translucent shapes hide nothing, not even each other
            self._draw(see_through)
            ctx.depth_mask = True
        pixels = np.frombuffer(target.read(components=3), np.uint8).reshape(height, width, 3)
        return pixels[::-1]  # GL counts rows from the bottom

    def _draw(self, items) -> None:
        if not items:
            return
        models = np.ascontiguousarray(np.stack([m for m, _, _ in items]).transpose(0, 2, 1), dtype="f4")
        model, colour = self.program["model"], self.program["colour"]
        for i, (_, rgba, vao) in enumerate(items):
            model.write(models[i])
            colour.value = tuple(rgba)
            vao.render()

    def release(self) -> None:
        self.batches.clear()
        for target in self.targets.values():
            target.release()
        self.targets.clear()
        self.ctx.release()
