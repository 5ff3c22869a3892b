"""The add-on as a person uses it: Blender with a window (under Xvfb), the sidebar's cefm tab
open, the Segment operator invoked as the button invokes it (modal, with progress), Esc
pressed during a long run, and the viewport drawn and captured.

    xvfb-run -a blender --factory-startup --enable-event-simulate --python tests/blender/window.py

with the environment of run.py. Checks, in order:
1. invoked on the Duck, the operator runs modal and finishes; the mesh has its parts and the
   viewport, captured, shows them in cefm's palette (pixels of at least as many distinct
   palette colours as parts, up to the 6 largest parts), where before it showed none;
2. clicking the sidebar's cefm tab opens the panel, which draws without error; the Parts
   slider at 2 leaves two part colours in the viewport;
3. invoked on a sphere of 1.3M triangles (seconds of work), Esc (a simulated key press)
   stops it: the operator ends within five seconds and the sphere is as it was.
Screenshots go to CEFM_BLENDER_OUT. Exits 0 when every check holds, else 1 with the reason."""

import os
import pathlib
import sys
import time
import traceback

import bpy
import numpy as np

import cefm  # noqa: E402
import cefm_blender  # noqa: E402

OUT = pathlib.Path(os.environ.get("CEFM_BLENDER_OUT", "/tmp/cefm-blender-tests"))
DATA = pathlib.Path(os.environ.get("CEFM_DATA_DIR", ""))
OUT.mkdir(parents=True, exist_ok=True)
log = []


def check(condition, what):
    log.append(("ok  " if condition else "FAIL") + " " + what)
    print(log[-1], flush=True)
    if not condition:
        raise AssertionError(what)


def view3d():
    window = bpy.context.window_manager.windows[0]
    area = next(a for a in window.screen.areas if a.type == 'VIEW_3D')
    region = next(r for r in area.regions if r.type == 'WINDOW')
    return window, area, region


def capture(name):
    """The 3D viewport's pixels as an (h, w, 3) uint8 array, saved as a PNG too. Nothing is
    selected while it is taken: the selection's orange outline is not a part colour."""
    selected = [o for o in bpy.context.view_layer.objects if o.select_get()]
    for o in selected:
        o.select_set(False)
    bpy.context.view_layer.update()
    window, area, region = view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.wm.redraw_timer(type='DRAW_WIN_SWAP', iterations=1)
    path = OUT / f"{name}.png"
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.screen.screenshot_area(filepath=str(path))
    image = bpy.data.images.load(str(path))
    w, h = image.size
    pixels = np.array(image.pixels[:], np.float32).reshape(h, w, 4)[::-1, :, :3]  # top down
    bpy.data.images.remove(image)
    for o in selected:
        o.select_set(True)
    return np.round(pixels * 255).astype(np.int32)


def scene_pixels(pixels):
    """The viewport without its header, toolbar, gizmos and sidebar: where the object is."""
    _, area, _ = view3d()
    ui = next(r for r in area.regions if r.type == 'UI')
    return pixels[120:-40, 70:ui.x - area.x - 100]


def palette_colours_seen(pixels, colours, tolerance=40, least=200):
    """How many of `colours` (sRGB) cover at least `least` pixels, within `tolerance` after
    the viewport's shading scales them (compared by hue: the colour's direction)."""
    p = pixels.reshape(-1, 3).astype(np.float64)
    bright = p.sum(axis=1) > 60
    p = p[bright]
    seen = 0
    for c in colours.astype(np.float64):
        # A shaded pixel of colour c is about s * c: compare directions and closeness.
        s = (p @ c) / max(c @ c, 1.0)
        near = np.linalg.norm(p - np.outer(s, c), axis=1) < tolerance * 0.5
        if np.count_nonzero(near & (s > 0.35)) >= least:
            seen += 1
    return seen


def invoke_segment():
    window, area, region = view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        return bpy.ops.object.cefm_segment('INVOKE_DEFAULT')


def running():
    from cefm_blender import operators
    return bool(operators.RUNNING)


DRAWN = {"count": 0, "errors": []}


def watch_panel():
    """Counts the panel's draws (and what they raise) as Blender makes them."""
    from cefm_blender import ui
    original = ui.CEFM_PT_panel.draw

    def draw(self, context):
        DRAWN["count"] += 1
        try:
            original(self, context)
        except Exception as e:
            DRAWN["errors"].append(repr(e))
            raise
    ui.CEFM_PT_panel.draw = draw


def click(window, x, y):
    window.event_simulate(type='MOUSEMOVE', value='NOTHING', x=x, y=y)
    window.event_simulate(type='LEFTMOUSE', value='PRESS', x=x, y=y)
    window.event_simulate(type='LEFTMOUSE', value='RELEASE', x=x, y=y)


def open_cefm_tab(window, area, ui):
    """Clicks the sidebar's tabs from the top down until the cefm panel draws."""
    right = ui.x + ui.width - 10
    top = ui.y + ui.height
    for step in range(60, ui.height, 20):
        before = DRAWN["count"]
        click(window, right, top - step)
        yield 0.3
        if DRAWN["count"] > before:
            return


def steps():
    watch_panel()
    cefm_blender.register()
    window, area, region = view3d()
    space = area.spaces.active
    space.show_region_ui = True
    space.shading.type = 'SOLID'
    space.shading.color_type = 'MATERIAL'
    space.shading.light = 'FLAT'  # colours as they are, for the pixel check
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)
    bpy.ops.import_scene.gltf(filepath=str(DATA / "gltf" / "Duck.glb"))
    duck = next(o for o in bpy.data.objects if o.type == 'MESH')
    for o in bpy.data.objects:
        o.select_set(o == duck)
    bpy.context.view_layer.objects.active = duck
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.view3d.view_selected()
    ui = next(r for r in area.regions if r.type == 'UI')
    # The splash screen closes on Esc, as for a person.
    window.event_simulate(type='ESC', value='PRESS')
    window.event_simulate(type='ESC', value='RELEASE')
    try:
        ui.active_panel_category = "cefm"
    except (AttributeError, TypeError):
        pass
    yield 0.5

    # 1. Modal run to the end; the parts show in the viewport.
    colours = cefm.part_colors(6)
    before = capture("before")
    check(palette_colours_seen(scene_pixels(before), colours) == 0, "no part colours before segmenting")
    check(invoke_segment() == {'RUNNING_MODAL'}, "the operator runs modal when invoked")
    start = time.monotonic()
    while running() and time.monotonic() - start < 60:
        yield 0.1
    check(not running(), "the modal operator finished")
    a = duck.data.attributes.get("cefm_part")
    check(a is not None, "the Duck has its cefm_part attribute")
    labels = np.empty(len(duck.data.polygons), np.int32)
    a.data.foreach_get("value", labels)
    parts = len(np.unique(labels))
    check(parts >= 2, f"the Duck has {parts} parts")
    yield 0.5
    after = capture("segmented")
    counts = np.bincount(labels)
    largest = int(min(6, parts, np.count_nonzero(counts >= 0.02 * len(labels))))
    seen = palette_colours_seen(scene_pixels(after), cefm.part_colors(parts)[np.argsort(-counts)[:largest]])
    check(seen >= largest, f"{seen} of the {largest} largest parts' colours show in the viewport")

    # 2. The panel, in the sidebar's cefm tab, clicked open as a person does.
    check(DRAWN["count"] == 0, "the panel does not draw while another tab is open")
    yield from open_cefm_tab(window, area, ui)
    check(DRAWN["count"] > 0 and not DRAWN["errors"],
          f"the cefm tab opens and its panel draws ({DRAWN['count']} draws, {DRAWN['errors']})")
    capture("panel")
    # The Parts slider re-cuts what shows.
    duck.cefm_parts = 2
    yield 0.5
    recut = capture("two-parts")
    check(palette_colours_seen(scene_pixels(recut), cefm.part_colors(6)) == 2, "two part colours show at 2 parts")

    # 3. Esc during a long run leaves the object as it was.
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=8)
    sphere = bpy.context.active_object
    materials = len(sphere.data.materials)
    yield 0.2
    check(invoke_segment() == {'RUNNING_MODAL'}, "the operator runs modal on the sphere")
    yield 1.0
    check(running(), "still running after a second")
    pressed = time.monotonic()
    window.event_simulate(type='ESC', value='PRESS')
    window.event_simulate(type='ESC', value='RELEASE')
    while running() and time.monotonic() - pressed < 30:
        yield 0.05
    stopped = time.monotonic() - pressed
    # Uninterrupted, the sphere takes 15-25 s (on its stand-in); Esc stops it in 1.5-3 s, the
    # library's preparation and simplification of so large a mesh checking the cancel flag
    # between their steps.
    check(not running() and stopped < 5.0, f"Esc stopped it in {stopped:.2f} s")
    check("cefm_part" not in sphere.data.attributes and "cefm_run" not in sphere.data
          and len(sphere.data.materials) == materials, "the sphere is unchanged")



def main():
    gen = steps()
    deadline = time.monotonic() + 300

    def tick():
        if time.monotonic() > deadline:
            log.append("FAIL the checks took more than 300 s")
            finish(1)
        try:
            return next(gen)
        except StopIteration:
            finish(0)
        except Exception:
            traceback.print_exc()
            finish(1)
        return None

    bpy.app.timers.register(tick, first_interval=1.0)


def finish(code):
    (OUT / "window.log").write_text("\n".join(log) + "\n")
    print(f"window checks: {'passed' if code == 0 else 'FAILED'}", flush=True)
    sys.stdout.flush()
    os._exit(code)


main()
