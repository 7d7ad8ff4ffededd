"""Test helpers around the real tools: the Khronos glTF validator and three.js's loaders (Node)
and the X_ITE X3D browser in headless Chromium (Playwright). Recipes: /work/shared/VALIDATORS.md,
docs/formats.md.

Install: ``npm ci --prefix tests/validators`` (exact versions from package-lock.json) and
Debian's ``chromium``. Without them the tests skip with the reason, except under CI
(``CI=true``), where a missing tool is a failure.
"""

from __future__ import annotations

import functools
import json
import math
import os
import shutil
import subprocess
import threading
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
NODE_MODULES = HERE / "node_modules"


def missing(reason: str):
    """Skip (or fail under CI) because a validation tool is missing."""
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"{reason} (CI=true: the validators must be installed)")
    pytest.skip(reason)


def need_node_package(package: str) -> None:
    if shutil.which("node") is None:
        missing("node is not installed")
    if not (NODE_MODULES / package).is_dir():
        missing(f"{package} is not installed: run `npm ci --prefix tests/validators`")


# ---- three.js loaders ------------------------------------------------------------------

def threejs_positions(path, times) -> dict:
    """``{"positions": [{node: [x, y, z]}, ...] (one per time), "errors", "duration"}``: a BVH
    / glTF file as three.js's own ``BVHLoader`` / ``GLTFLoader`` read it and its
    ``AnimationMixer`` plays it (Node, no browser); ``errors``: what the loaders printed with
    ``console.error``."""
    need_node_package("three")
    r = subprocess.run(["node", str(HERE / "threejs_positions.mjs"), str(path),
                        json.dumps([float(t) for t in times])], capture_output=True, text=True,
                       timeout=120)
    if r.returncode != 0:
        raise AssertionError(f"three.js could not read {path}: {r.stderr[-2000:]}")
    return json.loads(r.stdout)


# ---- glTF ------------------------------------------------------------------------------

def gltf_validate(path) -> dict:
    """The Khronos validator's report (numErrors, numWarnings, messages ...) for one file."""
    need_node_package("gltf-validator")
    r = subprocess.run(["node", str(HERE / "validate.mjs"), str(path)], capture_output=True,
                       text=True, timeout=120)
    try:
        return json.loads(r.stdout)
    except json.JSONDecodeError:
        raise AssertionError(f"validator failed: rc={r.returncode} {r.stdout} {r.stderr}") from None


# ---- X_ITE -----------------------------------------------------------------------------

INDEX_HTML = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<link rel="icon" href="data:,">
<script src="x_ite/x_ite.min.js"></script>
<style>html, body { margin: 0; } x3d-canvas { display: block; width: 640px; height: 480px; }</style>
</head>
<body>
<x3d-canvas splashScreen="false" contextMenu="false" notifications="false"></x3d-canvas>
</body>
</html>
"""

LOAD_JS = """async (url) => {
  await X3D();
  try { await X3D.getBrowser().loadURL(new X3D.MFString(url)); return null; }
  catch (e) { return String(e); }
}"""

# the value of a field of a DEF node, and the browser time it was read at
FIELD_JS = """([defName, field]) => {
  const b = X3D.getBrowser();
  const v = b.currentScene.getNamedNode(defName).getField(field).getValue();
  const t = b.getCurrentTime();
  if (v.angle !== undefined) return {t, v: [v.x, v.y, v.z, v.angle]};
  return {t, v: [v.x, v.y, v.z]};
}"""

# the TimeSensor's elapsed fraction and cycle time, read together with a joint rotation
SAMPLE_JS = """([jointDef, sensorDef]) => {
  const b = X3D.getBrowser();
  const s = b.currentScene;
  const r = s.getNamedNode(jointDef).rotation;
  const ts = s.getNamedNode(sensorDef);
  return {rotation: [r.x, r.y, r.z, r.angle], fraction: ts.fraction_changed,
          time: b.getCurrentTime(), cycleTime: ts.cycleTime,
          cycleInterval: ts.cycleInterval};
}"""

# world positions of every joint of a humanoid, composed with X_ITE's own Transform matrices
# (SFMatrix4f.setTransform: T(translation) T(center) R T(-center)), and the clock's fraction
POSITIONS_JS = """([humanoidDef, sensorDef]) => {
  const s = X3D.getBrowser().currentScene;
  const h = s.getNamedNode(humanoidDef);
  const isJoint = (n) => ["HAnimJoint", "Joint"].includes(n.getNodeTypeName());
  const roots = Array.from(h.skeleton ?? []).concat(Array.from(h.humanoidBody ?? []));
  const out = {};
  const visit = (j, parent) => {
    const local = new X3D.SFMatrix4f();
    local.setTransform(j.translation, j.rotation, j.scale, j.scaleOrientation, j.center);
    const world = local.multRight(parent);
    const p = world.multVecMatrix(j.center);
    out[j.name] = [p.x, p.y, p.z];
    for (const c of Array.from(j.children)) if (c && isJoint(c)) visit(c, world);
  };
  for (const r of roots) if (r && isJoint(r)) visit(r, new X3D.SFMatrix4f());
  const ts = sensorDef ? s.getNamedNode(sensorDef) : null;
  return {fraction: ts ? ts.fraction_changed : null, positions: out};
}"""

HUMANOID_JS = """(defName) => {
  const h = X3D.getBrowser().currentScene.getNamedNode(defName);
  return {type: h.getNodeTypeName(), joints: Array.from(h.joints).map(j => j.name),
          protos: Array.from(X3D.getBrowser().currentScene.protos).map(p => p.name),
          encoding: X3D.getBrowser().currentScene.encoding};
}"""


class _Quiet(SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


class XiteBrowser:
    """One Chromium page with X_ITE, serving files from a temporary folder."""

    def __init__(self, root: Path, browser):
        """``browser``: a Playwright Chromium browser (the suite's shared ``chromium`` fixture:
        Playwright's sync API allows one instance per thread)."""
        need_node_package("x_ite")
        self.root = root
        (root / "index.html").write_text(INDEX_HTML)
        link = root / "x_ite"
        if not link.exists():
            link.symlink_to(NODE_MODULES / "x_ite" / "dist", target_is_directory=True)
        self.server = ThreadingHTTPServer(("127.0.0.1", 0),
                                          functools.partial(_Quiet, directory=str(root)))
        threading.Thread(target=self.server.serve_forever, daemon=True).start()
        self.base = f"http://127.0.0.1:{self.server.server_port}/"
        self.problems: list[str] = []
        self.context = browser.new_context(viewport={"width": 640, "height": 480})
        self.page = self.context.new_page()
        self.page.on("console", self._console)
        self.page.on("pageerror", lambda e: self.problems.append(f"pageerror: {e}"))
        base = self.base
        self.page.route(lambda url: not url.startswith(base), self._abort)
        self.page.goto(base + "index.html")

    def _console(self, m):
        if m.type in ("error", "warning") and "GL Driver Message" not in m.text:
            self.problems.append(f"{m.type}: {m.text}")

    def _abort(self, route):
        self.problems.append(f"external request: {route.request.url}")
        route.abort()

    def load(self, src: Path) -> tuple[str | None, list[str]]:
        """Copy ``src`` into the served folder and load it: (loadURL error or None, problems)."""
        dst = self.root / src.name
        if src.resolve() != dst.resolve():
            shutil.copyfile(src, dst)
        self.problems.clear()
        error = self.page.evaluate(LOAD_JS, src.name)
        self.page.wait_for_timeout(100)  # let late console messages arrive
        return error, list(self.problems)

    def field(self, def_name: str, field: str):
        return self.page.evaluate(FIELD_JS, [def_name, field])

    def sample(self, joint_def: str, sensor_def: str) -> dict:
        return self.page.evaluate(SAMPLE_JS, [joint_def, sensor_def])

    def positions(self, humanoid_def: str, sensor_def: str | None) -> dict:
        return self.page.evaluate(POSITIONS_JS, [humanoid_def, sensor_def])

    def humanoid(self, def_name: str) -> dict:
        return self.page.evaluate(HUMANOID_JS, def_name)

    def evaluate(self, js: str, arg=None):
        return self.page.evaluate(js, arg)

    def wait(self, ms: int):
        self.page.wait_for_timeout(ms)

    def close(self):
        try:
            self.context.close()
        finally:
            self.server.shutdown()


def quat_from_sfrotation(r):
    x, y, z, a = r
    s = math.sin(a / 2) / (math.sqrt(x * x + y * y + z * z) or 1.0)
    return (math.cos(a / 2), x * s, y * s, z * s)


def same_rotation(r1, r2, tol=1e-6) -> bool:
    """SFRotations ``(x, y, z, angle)`` equal as rotations (quaternions up to sign)."""
    q1, q2 = quat_from_sfrotation(r1), quat_from_sfrotation(r2)
    return abs(sum(p * q for p, q in zip(q1, q2, strict=True))) > 1 - tol
