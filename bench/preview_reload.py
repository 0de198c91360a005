"""Measures save-to-reload latency of `sdfc preview` for each scene given (bench/preview.sh).

Each scene is copied (with examples/lib) into a temporary directory, served by its own
`sdfc preview --port 0`, and rewritten five times. Two times are taken from each write: to the
server's next `scene` event on /events (watcher, settling, compile), and to the page's next
posted frame (the page in headless Chromium on SwiftShader, in its self-test mode: fetch the
scene, build the draft pipeline with the browser's WGSL compiler, render the draft at 96x54 and
read it back, as the page shows it first after an edit; then the full pipeline's frame (built
in the background meanwhile), a second and a third frame (drawing alone: SwiftShader still
compiles during the second), and post). The draft's
time is the full frame's minus the time the page reports between the two. Medians of five saves, the slowest in
brackets. Usage: preview_reload.py SDFC CHROMIUM SCENE...; prints a Markdown table."""

import json, os, shutil, socket, statistics, subprocess, sys, tempfile, time

sdfc, chromium, scenes = sys.argv[1], sys.argv[2], sys.argv[3:]


def frame(port, token):
    s = socket.create_connection(("127.0.0.1", port), timeout=30)
    s.sendall(f"GET /frame?token={token} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n\r\n".encode())
    out = b""
    while chunk := s.recv(65536):
        out += chunk
    head, _, body = out.partition(b"\r\n\r\n")
    if b" 200 " not in head.split(b"\r\n")[0]:
        return {}
    return json.loads(body)


def wait_frame(port, token, version):
    deadline = time.time() + 120
    while (report := frame(port, token)).get("version", 0) < version:
        if time.time() > deadline:
            raise SystemExit(f"no frame of version {version} from the page")
        time.sleep(0.005)
    return report


def events(port, token):
    s = socket.create_connection(("127.0.0.1", port), timeout=30)
    s.sendall(f"GET /events?token={token} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n".encode())
    buf = b""
    while True:
        chunk = s.recv(4096)
        if not chunk:
            return
        buf += chunk
        while b"\n\n" in buf:
            block, buf = buf.split(b"\n\n", 1)
            lines = block.decode(errors="replace").splitlines()
            if "event: scene" in lines:
                yield next(l[6:] for l in lines if l.startswith("data: "))


print("| scene | lines | save to reload event, ms | save to the draft in the page, ms | save to the full frame, ms | of which building the draft's pipeline | a third frame |")
print("|---|---:|---:|---:|---:|---:|---:|")
for scene in scenes:
    with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as tmp:
        shutil.copytree(os.path.join(os.path.dirname(scene), "lib"), os.path.join(tmp, "lib"))
        path = os.path.join(tmp, os.path.basename(scene))
        # Every save changes the shader (a faint unshadowed light's intensity), so that no
        # cache in the browser or its driver can answer for the compile.
        text = open(scene).read()
        edit = lambda i: text + f"\nlight {{ direction: [0, 1, 0], intensity: 0.00{i}, shadow: 0 }}\n"
        open(path, "w").write(edit(0))
        server = subprocess.Popen([sdfc, "preview", path, "--port", "0"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        try:
            url = server.stdout.readline().split()[-1]
            port, token = url.removeprefix("http://127.0.0.1:").split("/?token=")
            port = int(port)
            stream = events(port, token)
            next(stream)
            browser = subprocess.Popen([chromium, "--headless=new", "--no-sandbox", "--enable-unsafe-webgpu",
                "--enable-features=Vulkan", "--use-vulkan=swiftshader", "--use-webgpu-adapter=swiftshader",
                "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-vulkan-surface",
                "--disable-background-networking", "--no-first-run", f"--user-data-dir={tmp}/profile",
                f"{url}&selftest=1&w=96&h=54"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            try:
                wait_frame(port, token, 1)
                event_ms, frame_ms, draft_ms, build_ms, again_ms = [], [], [], [], []
                for i in range(5):
                    time.sleep(0.3)
                    start = time.perf_counter()
                    open(path, "w").write(edit(i + 1))
                    next(stream)
                    event_ms.append((time.perf_counter() - start) * 1000)
                    report = wait_frame(port, token, i + 2)
                    # The page posts after drawing a second frame: that is not part of the wait.
                    full = (time.perf_counter() - start) * 1000 - report["ms"]["again"] - report["ms"]["again2"]
                    frame_ms.append(full)
                    # The draft was on screen this long before the full frame.
                    draft_ms.append(full - (report["ms"]["frame"] - report["ms"]["draft"]))
                    build_ms.append(report["ms"]["build"])
                    again_ms.append(report["ms"]["again2"])
            finally:
                browser.terminate()
                browser.wait()
            name = os.path.basename(scene)
            med = lambda xs: f"{statistics.median(xs):.0f}"
            print(f"| {name} | {text.count(chr(10))} | {med(event_ms)} ({max(event_ms):.0f}) | {med(draft_ms)} ({max(draft_ms):.0f}) "
                  f"| {med(frame_ms)} ({max(frame_ms):.0f}) | {med(build_ms)} | {med(again_ms)} |")
        finally:
            server.kill()
            server.wait()
