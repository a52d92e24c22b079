"""An interactive viewer: orbit a relief material with the mouse and switch methods by key.

Each frame is the ``gl`` backend's scene pass (:func:`reliefkit.render.gl_render.run_pass`, the
same rays, shading and settings as an offscreen ``render(..., backend="gl")``), run in the
window's own OpenGL context and shown 1:1, sRGB-encoded as ``reliefkit render`` writes PNGs, with
an overlay of the method, its settings, the frame time and the mean fetches per pixel.

Controls: left drag orbits the camera (view angle θ and azimuth), right drag moves the key light,
M / N next / previous method, + / − scale, ] / [ more / fewer layers or iterations,
S shadows (none, hard, soft), R reference plane, C silhouettes on / off (curved surfaces),
O overlay on / off, Esc quits.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .. import methods as registry
from .._atomic import write_bytes
from ..materials.material import Material
from ..scene import DirectionalLight, make_scene
from ..scene.scene import default_lights
from . import gl_context
from .cpu import as_material
from .gl_render import run_pass
from .output import encode_png, quantize

#: the parameter the [ and ] keys change, first one a method has
BUDGET_PARAMS: tuple[str, ...] = ("layers", "max_iterations", "max_steps", "cone_steps")
SHADOW_CYCLE: tuple[str, ...] = ("none", "hard", "soft")


class NoDisplayError(OSError):
    """There is no display to open a window on."""


@dataclass
class ViewState:
    """Everything a frame depends on: camera, light, method and its settings."""

    method: str
    scale: float
    view: float = 60.0
    azimuth: float = 30.0
    light_theta: float = 50.0
    light_phi: float = 135.0
    reference: str = "bottom"
    shadows: str = "none"
    width: int = 640
    height: int = 480
    params: dict[str, Any] = field(default_factory=dict)
    #: a built-in surface's name or a loaded mesh (reliefkit.scene.make_scene's ``surface``)
    surface: Any = "plane"

    def scene(self):
        key, fill = default_lights()
        key = DirectionalLight.from_angles(self.light_theta, self.light_phi, color=key.color,
                                           intensity=key.intensity)
        return make_scene(self.view, self.azimuth, width=self.width, height=self.height,
                          surface=self.surface, lights=(key, fill))

    def curved(self) -> bool:
        """Whether the surface is curved (a method's silhouettes default may depend on it)."""
        return self.scene().surface.curved

    def resolved(self) -> dict[str, Any]:
        return registry.get(self.method).resolve(self.params, curved=self.curved())

    def set_silhouettes(self, on: bool) -> None:
        """Silhouettes on or off, for the methods that support them."""
        if "silhouettes" in {p.name for p in registry.get(self.method).params}:
            self.params = {**self.params, "silhouettes": bool(on)}

    def toggle_silhouettes(self) -> None:
        """Silhouettes on or off, for the methods that support them."""
        self.set_silhouettes(not self.resolved().get("silhouettes", False))

    def budget_param(self) -> str | None:
        names = [p.name for p in registry.get(self.method).params]
        return next((name for name in BUDGET_PARAMS if name in names), None)

    def budget(self) -> int | None:
        """The value the [ and ] keys change (an adaptive layer count shows as its n_max)."""
        name = self.budget_param()
        if name is None:
            return None
        resolved = self.resolved()
        if name == "layers" and resolved["layers"] == 0:
            return int(resolved["n_max"])
        return int(resolved[name])

    def change_budget(self, factor: float) -> None:
        name = self.budget_param()
        if name is None:
            return
        current = self.budget() or 1
        new = max(1, round(current * factor) if factor > 1 else int(current * factor))
        if new == current:
            new = current + (1 if factor > 1 else -1)
        self.params = {**self.params, name: max(new, 1)}

    def label(self) -> str:
        budget = self.budget()
        parts = [self.method, f"s={self.scale:.3f}", f"θ={self.view:.0f}°",
                 f"{self.reference} plane"]
        if budget is not None:
            parts.append(f"{self.budget_param()}={budget}")
        if self.shadows != "none":
            parts.append(f"{self.shadows} shadows")
        if self.resolved().get("silhouettes"):
            parts.append("silhouettes")
        return "  ".join(parts)


def render_frame(material: Material, state: ViewState) -> tuple[np.ndarray, float, float]:
    """One frame of ``state``: the sRGB 8-bit image (H, W, 3), its seconds, the mean fetches."""
    frame = run_pass(state.scene(), material, state.method, state.resolved(), scale=state.scale,
                     reference=state.reference, shadows=state.shadows)
    fetches = frame.hit[..., 1][frame.extra[..., 3] > 0.5]  # every traced pixel
    mean_fetches = float(fetches.mean()) if fetches.size else 0.0
    image = quantize(frame.colour[..., :3], 8)
    return image, frame.seconds, mean_fetches


def _has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def run_viewer(material: Material, state: ViewState, *, screenshot: str | None = None,
               frames: int | None = None) -> int:
    """Open the window and run until it is closed (or ``frames`` frames were drawn).

    ``screenshot`` saves the first frame, read back from the window's framebuffer, as a PNG.
    Raises :class:`NoDisplayError` when there is no display.
    """
    if not _has_display():
        raise NoDisplayError("no display to open the viewer on (DISPLAY is not set); use "
                             "`reliefkit render --backend gl` offscreen, or run under xvfb-run")
    import moderngl
    import pyglet

    material = as_material(material)
    try:
        config = pyglet.gl.Config(major_version=3, minor_version=3, forward_compatible=True,
                                  double_buffer=True)
        window = pyglet.window.Window(state.width, state.height, caption="reliefkit view",
                                      config=config, resizable=False, vsync=False)
    except Exception as error:  # pyglet raises its own types per platform
        raise NoDisplayError(f"cannot open a window: {str(error).splitlines()[0]}") from None
    ctx = moderngl.create_context()
    gl_context.use_context(ctx)
    display = gl_context.program("passes/display.frag", None)
    quad = ctx.vertex_array(display, [])
    frame_texture = ctx.texture((state.width, state.height), 3, dtype="f1")
    overlay = pyglet.text.Label("", x=8, y=state.height - 8, anchor_y="top", font_size=11,
                                color=(255, 255, 255, 255), multiline=True,
                                width=state.width - 16)
    status = {"dirty": True, "overlay": True, "drawn": 0, "seconds": 0.0, "fetches": 0.0,
              "image": None}
    methods = [name for name in registry.names() if name in _drawable()]

    def redraw() -> None:
        image, seconds, fetches = render_frame(material, state)
        status.update(image=image, seconds=seconds, fetches=fetches, dirty=False)
        # GL rows run bottom-up
        frame_texture.write(np.ascontiguousarray(image[::-1]).tobytes())

    @window.event
    def on_draw() -> None:
        if status["dirty"]:
            redraw()
        ctx.screen.use()
        ctx.viewport = (0, 0, state.width, state.height)
        frame_texture.use(0)
        gl_context.set_uniforms(display, {"rk_frame": 0})
        quad.render(mode=moderngl.TRIANGLES, vertices=3)
        if screenshot is not None and status["drawn"] == 0:
            _save_screenshot(ctx, state, screenshot)
        if status["overlay"]:
            overlay.text = (f"{state.label()}\nframe {1000 * status['seconds']:.1f} ms   "
                            f"mean fetches {status['fetches']:.2f}   (M/N method, +/- scale, "
                            "[/] budget, S shadows, R plane)")
            overlay.draw()
        status["drawn"] += 1
        if frames is not None and status["drawn"] >= frames:
            pyglet.app.exit()

    @window.event
    def on_mouse_drag(x, y, dx, dy, buttons, modifiers) -> None:
        if buttons & pyglet.window.mouse.LEFT:
            state.azimuth = (state.azimuth - 0.4 * dx) % 360.0
            state.view = float(np.clip(state.view + 0.3 * dy, 0.0, 88.0))
        elif buttons & pyglet.window.mouse.RIGHT:
            state.light_phi = (state.light_phi - 0.4 * dx) % 360.0
            state.light_theta = float(np.clip(state.light_theta - 0.3 * dy, 0.0, 89.0))
        status["dirty"] = True

    @window.event
    def on_key_press(symbol, modifiers) -> None:
        key = pyglet.window.key
        if symbol in (key.M, key.N):
            index = methods.index(state.method) if state.method in methods else 0
            step = 1 if symbol == key.M else -1
            state.method = methods[(index + step) % len(methods)]
            state.params = {}
        elif symbol in (key.PLUS, key.EQUAL, key.NUM_ADD):
            state.scale = min(state.scale * 1.25, 1.0)
        elif symbol in (key.MINUS, key.NUM_SUBTRACT):
            state.scale = max(state.scale / 1.25, 1e-3)
        elif symbol == key.BRACKETRIGHT:
            state.change_budget(2.0)
        elif symbol == key.BRACKETLEFT:
            state.change_budget(0.5)
        elif symbol == key.S:
            state.shadows = SHADOW_CYCLE[(SHADOW_CYCLE.index(state.shadows) + 1) % 3]
        elif symbol == key.R:
            planes = list(registry.REFERENCE_PLANES)
            state.reference = planes[(planes.index(state.reference) + 1) % len(planes)]
        elif symbol == key.C:
            state.toggle_silhouettes()
        elif symbol == key.O:
            status["overlay"] = not status["overlay"]
        elif symbol == key.ESCAPE:
            window.close()
            return
        else:
            return
        status["dirty"] = True

    pyglet.clock.schedule_interval(lambda dt: None, 1 / 30)  # keep on_draw coming
    try:
        pyglet.app.run()
    finally:
        window.close()
        gl_context.use_context(None)
    return 0


def _drawable() -> set[str]:
    from .gl import shader_methods

    return set(shader_methods())


def _save_screenshot(ctx, state: ViewState, path: str) -> None:
    """The window's framebuffer as it is now (before the overlay), as an 8-bit PNG."""
    data = ctx.screen.read(viewport=(0, 0, state.width, state.height), components=3,
                           alignment=1)
    # moderngl selects GL_COLOR_ATTACHMENT0 as the read buffer, which the default framebuffer
    # answers with GL_INVALID_OPERATION (the pixels are read all the same); pyglet checks
    # glGetError after its own calls, so the flag is cleared here
    _ = ctx.error
    pixels = np.frombuffer(data, dtype=np.uint8).reshape(state.height, state.width, 3)[::-1]
    write_bytes(path, encode_png(np.ascontiguousarray(pixels)))


def with_state(state: ViewState, **changes: Any) -> ViewState:
    """A copy of ``state`` with ``changes`` (for scripts and tests)."""
    return replace(state, **changes)
