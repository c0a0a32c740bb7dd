"""The UI path of the long operators, in Debian's Blender 3.4 GUI under Xvfb: an operator
invoked from the 3D view runs modal (core on a worker thread, progress, status text); Esc
cancels it and leaves the mesh unchanged; without Esc it finishes and writes its results.

    xvfb-run -a -s "-screen 0 1280x720x24" blender --factory-startup --enable-event-simulate \\
        --python blender_addon/tests/blender_gui_cancel.py -- blender_addon/dist/slicekit-0.1.0-legacy.zip

Exits 0 when every check passed (prints "blender-gui: N passed, M failed").
"""

import os
import sys
import time

import bpy

ZIP = sys.argv[sys.argv.index("--") + 1]
state = {"passed": 0, "failed": 0, "t0": 0.0, "phase": "setup"}


def check(cond, what):
    state["passed" if cond else "failed"] += 1
    if not cond:
        print("FAIL", what, file=sys.stderr)


def view3d():
    win = bpy.context.window_manager.windows[0]
    for area in win.screen.areas:
        if area.type == "VIEW_3D":
            region = next(r for r in area.regions if r.type == "WINDOW")
            return win, area, region
    raise RuntimeError("no 3D view")


def invoke_msp():
    win, area, region = view3d()
    with bpy.context.temp_override(window=win, area=area, region=region):
        return bpy.ops.slicekit.msp("INVOKE_DEFAULT", show_slice=False)


def modal_outcome(timeout):
    """The last modal run's outcome, or None while it runs (for at most `timeout` s since t0)."""
    last = sys.modules["slicekit_addon.core"]._LAST_MODAL
    if last["outcome"] is None and time.time() - state["t0"] < timeout:
        return None
    return last


def finish():
    print(f"blender-gui ({bpy.app.version_string}): {state['passed']} passed, {state['failed']} failed", flush=True)
    os._exit(1 if state["failed"] else 0)


def tick():
    ob = bpy.data.objects.get("Sphere")
    phase = state["phase"]
    try:
        if phase == "setup":
            bpy.ops.preferences.addon_install(filepath=os.path.abspath(ZIP), overwrite=True)
            bpy.ops.preferences.addon_enable(module="slicekit_addon")
            for o in list(bpy.data.objects):
                bpy.data.objects.remove(o)
            bpy.ops.mesh.primitive_uv_sphere_add(segments=256, ring_count=128)  # 65 k triangles: MSP takes seconds
            check(invoke_msp() == {"RUNNING_MODAL"}, "invoked from the 3D view: modal")
            state.update(phase="cancel", t0=time.time())
            return 0.3
        if phase == "cancel":
            win = bpy.context.window_manager.windows[0]
            win.event_simulate(type="ESC", value="PRESS")
            win.event_simulate(type="ESC", value="RELEASE")
            state.update(phase="cancelled", t0=time.time())
            return 0.5
        if phase == "cancelled":
            # The modal operator ends on its next timer tick after the core stopped.
            last = modal_outcome(30)
            if last is None:
                return 0.1
            latency = time.time() - state["t0"]
            check(last["outcome"] == "cancelled" and latency < 2.0, f"Esc cancelled the run ({last['outcome']}, {latency:.2f} s after Esc)")
            check("msp" not in ob.data.attributes, "Esc cancelled: no msp attribute written")
            last["outcome"] = None
            check(invoke_msp() == {"RUNNING_MODAL"}, "invoked again")
            state.update(phase="running", t0=time.time())
            return 0.5
        if phase == "running":
            last = modal_outcome(120)
            if last is None:
                return 0.2
            check(last["outcome"] == "finished", f"the second run finished ({last['outcome']})")
            a = ob.data.attributes.get("msp")
            check(a is not None and a.domain == "POINT", f"without Esc the modal run finished ({time.time() - state['t0']:.1f} s)")
            check(ob.data.color_attributes.get("msp_color") is not None, "and wrote the colour attribute")
            finish()
    except Exception as e:  # any error fails the run
        import traceback

        traceback.print_exc()
        check(False, f"{phase}: {e}")
        finish()
    return None


bpy.app.timers.register(tick, first_interval=1.0)
