#!/usr/bin/env python3
"""vpsim's functional tier against VTK's vtkFixedPointVolumeRayCastMapper, one thread, CPU seconds.

For each scene (testbench/regress/<name>/scene.yaml) and mode (composite: front-to-back
unshaded; shaded: front-to-back with the scene's lights, or aneurism's when it has none;
mip: maximum intensity of alpha), the same volume, image size, view angles, sample
distance and transfer function are rendered by

  * vpsim:  build/vpsim render SCENE -p ... --mode functional --threads 1 -q --no-png
            (CPU seconds from its end-of-run line: the render alone, the volume load and
            scene parsing excluded), and
  * VTK:    vtkFixedPointVolumeRayCastMapper offscreen in a venv with `vtk` from PyPI
            (made on first use, default build/vtkvenv), one thread
            (vtkMultiThreader.SetGlobalMaximumNumberOfThreads(1)); CPU seconds
            (time.process_time) of the first Render() with the volume, after the reader has
            loaded the file and an empty Render() has made the OpenGL context: the mapper's
            own set-up (its min-max blocks) is counted, as vpsim's block min-max is.

Runs are interleaved (vpsim, VTK, vpsim, VTK, ...) so both see the same machine load; each
figure is the median of --runs runs. The table (ratio = vpsim / VTK CPU seconds; below 1 is
vpsim faster) is printed and written to --out (markdown).

Scene translation: the table's points [x, r, g, b, a] (domain native: x is the file's value;
fraction: x times the field's largest value) become a vtkColorTransferFunction and a
vtkPiecewiseFunction (linear between points, clamped); sample distance 1 voxel along the
ray (vpsim: one sample per voxel slice, z_sampling 1); parallel projection with the volume's
bounding sphere filling the smaller image side (vpsim's zoom 1); the camera turned by the
scene's azimuth and elevation (VTK's camera conventions may mirror the view; the work per
image is the same); shading with the scene's first light's direction as a VTK light.

    python3 scripts/bench_vs_vtk.py                       # aneurism engine bonsai x 3 modes, 5 runs
    python3 scripts/bench_vs_vtk.py --quick               # engine composite, 256², 1 run: plumbing
    python3 scripts/bench_vs_vtk.py --images DIR          # also writes both sides' images (PNG)
    python3 scripts/bench_vs_vtk.py --translate aneurism shaded   # print what each side gets
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = ["aneurism", "engine", "bonsai"]
MODES = ["composite", "shaded", "mip"]
LINE_CPU = re.compile(r"samples (\d+), host ([0-9.]+) s \(([0-9.]+) s CPU\)")
# vtkFixedPointVolumeRayCastMapper always stops a ray once its remaining opacity (15-bit fixed
# point) is below 0xff: accumulated opacity above 1 - 255/32767. vpsim's composite runs use
# the same early ray termination threshold (--no-ert: none).
VTK_ERT = 1.0 - 255.0 / 32767.0
# aneurism's lights and material, for a scene without shading in mode "shaded".
DEFAULT_SHADING = {"lights": [{"direction": [-0.4, 0.5, 1.0], "intensity": 1.0}],
                   "material": {"emissive": 0.25, "diffuse": 0.7, "specular": 0.3, "exponent": 20}}


def load_yaml(path):
    try:
        import yaml
    except ImportError:
        sys.exit("bench_vs_vtk: needs PyYAML (python3-yaml) to read the scene files")
    with open(path) as f:
        return yaml.safe_load(f)


def translate(scene_name, mode, size, ert=True):
    """(vpsim overrides, VTK spec) for one scene and mode."""
    if mode not in MODES:
        raise ValueError(f"unknown mode {mode!r} (one of {', '.join(MODES)})")
    path = scene_name if scene_name.endswith(".yaml") else os.path.join(
        ROOT, "testbench", "regress", scene_name, "scene.yaml")
    if not os.path.exists(path):
        raise ValueError(f"no scene {path}")
    sc = load_yaml(path)
    vol = sc.get("volume", {})
    if "file" not in vol or not vol["file"].endswith(".vti"):
        raise ValueError(f"{path}: the VTK side reads .vti volumes only (volume.file)")
    cls = sc.get("classification", {})
    if cls.get("order", "interpolate_first") != "interpolate_first" or "tables" in cls:
        raise ValueError(f"{path}: one interpolate-first table only")
    table = cls.get("table", {})
    if "points" not in table:
        raise ValueError(f"{path}: classification.table.points needed (a table file is not translated)")
    domain = table.get("domain", "fraction")
    shading = sc.get("shading") if sc.get("shading", {}).get("enabled") else None
    if mode == "shaded" and shading is None:
        shading = DEFAULT_SHADING
    cam = sc.get("camera", {})
    overrides = [f"camera.image=[{size}, {size}]", "z_sampling=1",
                 "blend.mode=" + ("mip" if mode == "mip" else "front_to_back")]
    if mode == "mip":
        overrides.append("blend.channel=a")
    elif ert:
        overrides += ["early_ray_termination.enabled=true", f"early_ray_termination.threshold={VTK_ERT:.6f}"]
    overrides.append("shading.enabled=" + ("true" if mode == "shaded" else "false"))
    if mode == "shaded" and not sc.get("shading", {}).get("enabled"):
        light = shading["lights"][0]
        m = shading["material"]
        overrides += [f"shading.lights=[{{direction: {light['direction']}, intensity: {light['intensity']}}}]",
                      "shading.material={" + ", ".join(f"{k}: {v}" for k, v in m.items()) + "}"]
    spec = {
        "volume": os.path.normpath(os.path.join(ROOT, vol["file"])),  # scene paths are relative to the project root
        "points": table["points"], "domain": domain, "size": size,
        "azimuth": cam.get("azimuth", 30.0), "elevation": cam.get("elevation", 20.0),
        "mode": mode, "shading": shading if mode == "shaded" else None,
    }
    return path, overrides, spec


def vtk_worker(spec_file):
    """Runs inside the VTK venv: one render, prints 'vtk cpu SECONDS'."""
    import time
    import vtk
    with open(spec_file) as f:
        s = json.load(f)
    vtk.vtkMultiThreader.SetGlobalMaximumNumberOfThreads(1)
    reader = vtk.vtkXMLImageDataReader()
    reader.SetFileName(s["volume"])
    reader.Update()
    img = reader.GetOutput()
    lo, hi = img.GetScalarRange()
    scale = 1.0 if s["domain"] == "native" else (255.0 if hi <= 255 else 65535.0)
    ctf, otf = vtk.vtkColorTransferFunction(), vtk.vtkPiecewiseFunction()
    for x, r, g, b, a in s["points"]:
        ctf.AddRGBPoint(x * scale, r, g, b)
        otf.AddPoint(x * scale, a)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    prop.SetScalarOpacityUnitDistance(1.0)
    prop.SetInterpolationTypeToLinear()
    if s["shading"]:
        m = s["shading"]["material"]
        prop.ShadeOn()
        prop.SetAmbient(m.get("emissive", 0.2))
        prop.SetDiffuse(m.get("diffuse", 0.7))
        prop.SetSpecular(m.get("specular", 0.3))
        prop.SetSpecularPower(m.get("exponent", 20))
    mapper = vtk.vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputData(img)
    mapper.SetNumberOfThreads(1)
    mapper.AutoAdjustSampleDistancesOff()
    mapper.SetSampleDistance(min(img.GetSpacing()))
    if s["mode"] == "mip":
        mapper.SetBlendModeToMaximumIntensity()
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    ren = vtk.vtkRenderer()
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(s["size"], s["size"])
    win.AddRenderer(ren)
    win.Render()  # the OpenGL context, outside the timing
    ren.AddVolume(volume)
    if s["shading"]:
        d = s["shading"]["lights"][0]["direction"]
        light = vtk.vtkLight()
        light.SetLightTypeToCameraLight()
        light.SetPosition(*d)
        light.SetFocalPoint(0, 0, 0)
        ren.AddLight(light)
    cam = ren.GetActiveCamera()
    cam.ParallelProjectionOn()
    ren.ResetCamera()
    b = volume.GetBounds()
    cam.SetParallelScale(0.5 * ((b[1] - b[0]) ** 2 + (b[3] - b[2]) ** 2 + (b[5] - b[4]) ** 2) ** 0.5)
    cam.Azimuth(s["azimuth"])
    cam.Elevation(s["elevation"])
    cam.OrthogonalizeViewUp()
    t0 = time.process_time()
    win.Render()
    cpu = time.process_time() - t0
    if s.get("png"):
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(win)
        writer = vtk.vtkPNGWriter()
        writer.SetFileName(s["png"])
        writer.SetInputConnection(grab.GetOutputPort())
        writer.Write()
    print(f"vtk cpu {cpu:.6f}")


def ensure_venv(venv):
    py = os.path.join(venv, "bin", "python")
    if os.path.exists(py) and subprocess.run([py, "-c", "import vtk"], capture_output=True).returncode == 0:
        return py
    print(f"bench_vs_vtk: making {venv} with vtk from PyPI", file=sys.stderr)
    subprocess.run([sys.executable, "-m", "venv", venv], check=True)
    r = subprocess.run([py, "-m", "pip", "install", "-q", "vtk"])
    if r.returncode != 0:
        sys.exit(f"bench_vs_vtk: pip install vtk into {venv} failed")
    return py


def run_vpsim(vpsim, scene, overrides, out, png=False):
    cmd = [vpsim, "render", scene, "--mode", "functional", "--threads", "1", "-q", "-o", out]
    if not png:
        cmd.append("--no-png")
    for o in overrides:
        cmd += ["-p", o]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    m = LINE_CPU.search(r.stdout)
    if r.returncode != 0 or not m:
        sys.exit(f"bench_vs_vtk: {' '.join(cmd)} failed:\n{r.stdout}{r.stderr}")
    return float(m.group(3))


def run_vtk(py, spec_file):
    r = subprocess.run([py, os.path.abspath(__file__), "--vtk-worker", spec_file],
                       capture_output=True, text=True)
    m = re.search(r"vtk cpu ([0-9.]+)", r.stdout)
    if r.returncode != 0 or not m:
        sys.exit(f"bench_vs_vtk: the VTK render failed:\n{r.stdout}{r.stderr}")
    return float(m.group(1))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", nargs="+", default=SCENES)
    ap.add_argument("--modes", nargs="+", default=MODES, choices=MODES)
    ap.add_argument("--runs", type=int, default=5, help="runs per side (median), at least 1")
    ap.add_argument("--size", type=int, default=512, help="image side in pixels")
    ap.add_argument("--vpsim", default=os.path.join(ROOT, "build", "vpsim"))
    ap.add_argument("--venv", default=os.path.join(ROOT, "build", "vtkvenv"))
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "bench_vs_vtk.md"))
    ap.add_argument("--quick", action="store_true", help="engine, composite, 256², 1 run")
    ap.add_argument("--no-ert", action="store_true",
                    help="vpsim composite without early ray termination (VTK always terminates)")
    ap.add_argument("--images", help="write each scene and mode's images (vpsim and VTK PNG) to this folder")
    ap.add_argument("--translate", nargs=2, metavar=("SCENE", "MODE"),
                    help="print the vpsim overrides and the VTK spec of one scene and mode, render nothing")
    ap.add_argument("--vtk-worker", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.vtk_worker:
        return vtk_worker(args.vtk_worker)
    if args.translate:
        try:
            path, overrides, spec = translate(args.translate[0], args.translate[1], args.size, not args.no_ert)
        except ValueError as e:
            sys.exit(f"bench_vs_vtk: {e}")
        print(json.dumps({"scene": os.path.relpath(path, ROOT), "vpsim_overrides": overrides,
                          "vtk": dict(spec, volume=os.path.relpath(spec["volume"], ROOT))}, indent=1))
        return
    if args.quick:
        args.scenes, args.modes, args.size, args.runs = ["engine"], ["composite"], 256, 1
    if args.runs < 1 or args.size < 1:
        sys.exit("bench_vs_vtk: --runs and --size must be at least 1")
    if not os.path.exists(args.vpsim):
        sys.exit(f"bench_vs_vtk: {args.vpsim} not found; run scripts/setup.sh first")
    try:
        jobs = [(n, m) + translate(n, m, args.size, not args.no_ert) for n in args.scenes for m in args.modes]
    except ValueError as e:
        sys.exit(f"bench_vs_vtk: {e}")
    py = ensure_venv(args.venv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, mode, path, overrides, spec in jobs:
            spec_file = os.path.join(tmp, "spec.json")
            out = os.path.join(tmp, "o.exr")
            if args.images:
                os.makedirs(args.images, exist_ok=True)
                out = os.path.join(os.path.abspath(args.images), f"{name}-{mode}-vpsim.exr")
                spec = dict(spec, png=os.path.join(os.path.abspath(args.images), f"{name}-{mode}-vtk.png"))
            with open(spec_file, "w") as f:
                json.dump(spec, f)
            ours, theirs = [], []
            for _ in range(args.runs):  # interleaved
                ours.append(run_vpsim(args.vpsim, path, overrides, out, bool(args.images)))
                theirs.append(run_vtk(py, spec_file))
            a, b = statistics.median(ours), statistics.median(theirs)
            rows.append((name, mode, a, b, a / b if b > 0 else float("inf")))
            print(f"{name:<10} {mode:<10} vpsim {a:.3f} s  VTK {b:.3f} s  ratio {rows[-1][4]:.2f}  "
                  f"(vpsim {', '.join(f'{x:.3f}' for x in ours)}; VTK {', '.join(f'{x:.3f}' for x in theirs)})",
                  flush=True)
    lines = [f"| scene | mode | vpsim functional, 1 thread (CPU s) | VTK fixed-point, 1 thread (CPU s) | ratio |",
             "|---|---|---|---|---|"]
    lines += [f"| {n} | {m} | {a:.3f} | {b:.3f} | {r:.2f} |" for n, m, a, b, r in rows]
    text = "\n".join(lines) + (f"\n\n{args.size}² image, median of {args.runs} interleaved runs, vpsim composite "
                                f"{'without' if args.no_ert else 'with'} early ray termination at {VTK_ERT:.6f}.\n")
    print(text)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        f.write(text)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
