#!/usr/bin/env python3
"""The web view in a real browser: Debian's chromium, headless, driven by chromedriver through
Selenium, against a real pto-server process.

A doors job is submitted through the gRPC API (the pto CLI) while another job holds the only
worker, so the page is open before planning starts. The test waits until the tree is drawn,
checks one branch per hypothesis, sees the drawing change when a better tree arrives, hovers a
branch and clicks an observation node, cancels from the page (GetJob then says CANCELLED) and
compares every drawn hypothesis cost with what GetJob reports; no console errors. A second,
token-protected server refuses its endpoints without the token and shows only the token form.
With postgresql-15 installed, two replicas share a throwaway cluster: a job submitted through
A's web view is followed on B's page (from its shared row, every second), drawn, and cancelled
there.

Usage: web_view_browser_test.py PTO_SERVER PTO_CLI SOURCE_DIR ARTEFACT_DIR
Exit 77 (skipped) only when chromium or chromedriver cannot start here.
"""

import json
import os
import shutil
import socket
import re
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

SKIP = 77
HYPOTHESES = 8  # scenes/doors.json: 3 doors, every combination


def log(message):
    print(message, flush=True)


def start_browser():
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError as e:
        log(f"SKIP: python3-selenium is not installed ({e})")
        sys.exit(SKIP)
    options = webdriver.ChromeOptions()
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--window-size=1400,1200"):
        options.add_argument(flag)
    options.binary_location = "/usr/bin/chromium"
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    try:
        return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
    except Exception as e:  # noqa: BLE001 - any failure to start the browser means "cannot run here"
        log(f"SKIP: chromium cannot start here: {str(e).splitlines()[0] if str(e) else e!r}")
        sys.exit(SKIP)


class Server:
    """A pto-server process on free loopback ports."""

    def __init__(self, binary, extra=()):
        self.process = subprocess.Popen(
            [binary, "--listen", "127.0.0.1:0", "--web-address", "127.0.0.1:0", "--workers", "1",
             "--log-level", "warn", *extra],
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        self.grpc = self.web = None
        deadline = time.time() + 20
        while time.time() < deadline and (self.grpc is None or self.web is None):
            line = self.process.stdout.readline()
            if not line:
                raise RuntimeError("pto-server exited before it served")
            if m := re.match(r"pto-server listening on (\S+)", line):
                self.grpc = m.group(1)
            if m := re.match(r"web view on (\S+)", line):
                self.web = m.group(1).rstrip("/")
        if self.web is None:
            raise RuntimeError("pto-server did not print its web view's address")

    def stop(self):
        self.process.terminate()
        try:
            self.process.wait(10)
        except subprocess.TimeoutExpired:
            self.process.kill()


class Postgres:
    """A throwaway PostgreSQL 15 cluster on a free loopback port (url is None where it cannot run)."""

    BIN = "/usr/lib/postgresql/15/bin"

    def __init__(self):
        self.url = None
        self.dir = None
        if not os.path.exists(self.BIN + "/initdb"):
            self.why = "postgresql-15 is not installed"
            return
        self.dir = tempfile.mkdtemp(prefix="pto-web-pg-")
        self.user = ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []
        if self.user:
            shutil.chown(self.dir, "postgres")
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            self.port = s.getsockname()[1]
        data = os.path.join(self.dir, "data")
        steps = [[self.BIN + "/initdb", "-D", data, "-A", "trust", "-U", "postgres"],
                 [self.BIN + "/pg_ctl", "-D", data, "-w", "-l", os.path.join(self.dir, "log"), "-o",
                  f"-p {self.port} -k {self.dir} -c listen_addresses=127.0.0.1", "start"]]
        for step in steps:
            result = subprocess.run(self.user + step, capture_output=True, text=True, timeout=60)
            if result.returncode != 0:
                self.why = f"{os.path.basename(step[0])} failed: {result.stderr.strip()[:200]}"
                return
        self.url = f"postgresql://postgres@127.0.0.1:{self.port}/postgres"

    def stop(self):
        if self.url:
            subprocess.run(self.user + [self.BIN + "/pg_ctl", "-D", os.path.join(self.dir, "data"),
                                        "-m", "immediate", "stop"], capture_output=True, timeout=60)
        if self.dir:
            shutil.rmtree(self.dir, ignore_errors=True)


def cli(binary, server, *args, token=None):
    command = [binary, "--server", server.grpc] + (["--token", token] if token else []) + list(args)
    result = subprocess.run(command, capture_output=True, text=True, timeout=30)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(command)}: exit {result.returncode}: {result.stderr}")
    return result.stdout


def get_job(binary, server, job_id):
    return json.loads(cli(binary, server, "job", "get", job_id, "--json"))


def wait_for(what, predicate, timeout=25.0, interval=0.1):
    from selenium.common.exceptions import StaleElementReferenceException
    deadline = time.time() + timeout
    while time.time() < deadline:
        try:
            value = predicate()
        except StaleElementReferenceException:  # the page redrew what we held: look again
            value = None
        if value:
            return value
        time.sleep(interval)
    raise AssertionError(f"timed out waiting for {what}")


def drawn_tree(driver):
    """The map's improvement count, expected cost and every branch's hypothesis, cost, points."""
    return driver.execute_script("""
      const map = document.getElementById('map');
      return {
        improvements: Number(map.dataset.improvements || 0),
        expectedCost: map.dataset.expectedCost,
        branches: [...map.querySelectorAll('.branch')].map((g) => ({
          hypothesis: g.dataset.hypothesis, cost: Number(g.dataset.cost), solved: g.dataset.solved,
          lines: [...g.querySelectorAll('polyline')].map((p) => p.getAttribute('points')) })),
        listed: [...document.querySelectorAll('#hypotheses li')].map((li) => ({
          hypothesis: li.dataset.hypothesis, cost: Number(li.dataset.cost) })),
      };""")


def check_live_job(driver, binary, source_dir, artefacts):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    server = Server(binary["server"])
    try:
        cli(binary["cli"], server, "scene", "put", os.path.join(source_dir, "scenes", "doors.json"))
        # The only worker is busy with a first job, so the watched one is queued when the page opens.
        blocker = cli(binary["cli"], server, "plan", "--scene", "doors", "--time", "30s", "--detach").strip()
        job_id = cli(binary["cli"], server, "plan", "--scene", "doors", "--time", "25s", "--seed", "11",
                     "--detach").strip()
        driver.get(f"{server.web}/jobs/{job_id}")
        wait_for("the queued state on the page",
                 lambda: driver.execute_script("return document.body.dataset.state") == "queued")
        wait_for("the scene drawn", lambda: driver.find_elements(By.CSS_SELECTOR, "#map .obstacle"))
        cli(binary["cli"], server, "job", "cancel", blocker)

        first = wait_for("the first tree drawn", lambda: (t := drawn_tree(driver))["improvements"] >= 1 and t)
        log(f"first tree drawn: expected cost {first['expectedCost']}")
        assert len(first["branches"]) == HYPOTHESES, first["branches"]
        assert all(b["lines"] for b in first["branches"]), "a hypothesis without a drawn branch"
        better = wait_for("a better tree drawn", lambda: (t := drawn_tree(driver))["improvements"] >
                          first["improvements"] and t)
        assert better["branches"] != first["branches"], "a better tree arrived but the drawing did not change"
        assert float(better["expectedCost"]) != float(first["expectedCost"]) or better["branches"] != first["branches"]
        log(f"better tree drawn: expected cost {better['expectedCost']} (improvement {better['improvements']})")

        # The screenshot kept as an artefact (and, with PTO_WEB_SCREENSHOT=FILE, the one for the docs).
        os.makedirs(artefacts, exist_ok=True)
        driver.save_screenshot(os.path.join(artefacts, "web_view_job.png"))
        if os.environ.get("PTO_WEB_SCREENSHOT"):
            driver.save_screenshot(os.environ["PTO_WEB_SCREENSHOT"])

        # Hover a branch: its hypotheses; click an observation node: what is seen there.
        # A real mouse move onto a vertex of a drawn motion (offsets are from the map's centre);
        # again if a better tree replaced the drawing in between.
        def hover_branch():
            dx, dy = driver.execute_script("""
              const map = document.getElementById('map');
              const line = [...map.querySelectorAll('.branch polyline')].find((p) => p.points.length > 2);
              const p = line.points[Math.floor(line.points.length / 2)].matrixTransform(line.getScreenCTM());
              const box = map.getBoundingClientRect();
              return [p.x - (box.left + box.width / 2), p.y - (box.top + box.height / 2)];""")
            ActionChains(driver).move_to_element_with_offset(driver.find_element(By.ID, "map"), int(dx), int(dy)).perform()
            time.sleep(0.2)
            e = driver.find_element(By.ID, "tooltip")
            return e.is_displayed() and e
        tooltip = wait_for("the branch tooltip", hover_branch, timeout=10)
        assert "hypothes" in tooltip.text, tooltip.text
        # A click on an observation node (found and clicked in one step: a better tree may
        # replace the drawing at any time) shows what is seen there and the outcome branches.
        driver.execute_script("""document.querySelector('#map .obs-node')
            .dispatchEvent(new MouseEvent('click', {bubbles: true}))""")
        wait_for("the observation card", lambda: driver.find_element(By.ID, "node-card").is_displayed())
        outcomes = driver.execute_script(
            "return [...document.querySelectorAll('#node-info li.outcome')].map((li) => li.textContent)")
        assert len(outcomes) >= 2 and all(o.startswith("sees ") for o in outcomes), outcomes
        log(f"observation node: {len(outcomes)} outcome branches")
        driver.save_screenshot(os.path.join(artefacts, "web_view_observation.png"))

        # Cancel from the page; GetJob (gRPC) says CANCELLED, and the page draws GetJob's tree.
        driver.find_element(By.ID, "cancel").click()
        wait_for("GetJob to show CANCELLED",
                 lambda: get_job(binary["cli"], server, job_id).get("state") == "JOB_STATE_CANCELLED")
        wait_for("the page to show cancelled",
                 lambda: driver.execute_script("return document.body.dataset.state") == "cancelled")
        job = get_job(binary["cli"], server, job_id)
        reported = {c["hypothesis"]: c.get("cost", 0.0) for c in job["best"]["hypothesis_costs"]}
        final = wait_for("the final tree drawn", lambda: (t := drawn_tree(driver)) and
                         abs(float(t["expectedCost"]) - job["best"]["expected_cost"]) < 1e-9 and t)
        drawn = {b["hypothesis"]: b["cost"] for b in final["branches"]}
        listed = {li["hypothesis"]: li["cost"] for li in final["listed"]}
        assert set(drawn) == set(reported) and len(drawn) == HYPOTHESES, (drawn, reported)
        for name, cost in reported.items():
            assert abs(drawn[name] - cost) < 1e-9, (name, drawn[name], cost)
            assert abs(listed[name] - cost) < 1e-9, (name, listed[name], cost)
        log(f"cancelled from the page; {len(drawn)} branches with GetJob's costs")

        driver.get(server.web + "/")
        wait_for("the job in the list", lambda: driver.find_elements(By.CSS_SELECTOR, f"#jobs tr[data-job='{job_id}']"))
        wait_for("the stored scene in the list", lambda: driver.find_elements(By.CSS_SELECTOR, "#scenes tr[data-scene='doors']"))
        driver.save_screenshot(os.path.join(artefacts, "web_view_list.png"))

        # The form starts a plan on the stored scene; the page then follows the new job.
        from selenium.webdriver.support.ui import Select
        wait_for("the scene in the form", lambda: driver.find_elements(By.CSS_SELECTOR, "#start-scene option[value='doors']"))
        Select(driver.find_element(By.ID, "start-scene")).select_by_value("doors")
        budget = driver.find_element(By.ID, "start-budget")
        budget.clear()
        budget.send_keys("1")
        driver.find_element(By.ID, "start-label").send_keys("from-the-page")
        driver.find_element(By.CSS_SELECTOR, "#start button").click()
        wait_for("the new job's page", lambda: "/jobs/" in driver.current_url and job_id not in driver.current_url)
        started = driver.current_url.rsplit("/", 1)[1]
        assert get_job(binary["cli"], server, started)["label"] == "from-the-page"
        wait_for("the new job's tree", lambda: drawn_tree(driver)["improvements"] >= 1)
        # The list's label filter keeps only that job.
        driver.get(server.web + "/")
        driver.find_element(By.ID, "filter-label").send_keys("from-the")
        # (read in one step: the list is rebuilt every 2 s)
        wait_for("the filtered list", lambda: driver.execute_script(
            "return [...document.querySelectorAll('#jobs tbody tr')].map((r) => r.dataset.job)") == [started])
        log(f"started {started} from the form; the label filter lists only it")
    finally:
        server.stop()


def check_sensor_views(driver, binary, source_dir, artefacts):
    """Every sensor's view at the observation nodes (robot.sensors): doors.json with its camera as
    sensor "front" and a 2 m range sensor "lidar" on the robot's origin; at each observation node
    the page draws the camera's wedge and the range circle, centred on the node, of radius 2/8 of
    the wedge's 8 m edge."""
    from selenium.webdriver.common.by import By

    with open(os.path.join(source_dir, "scenes", "doors.json")) as f:
        scene = json.load(f)
    scene["id"] = "doors_sensors"
    camera = scene["robot"].pop("camera")
    scene["robot"]["sensors"] = [{"name": "front", "camera": camera},
                                 {"name": "lidar", "range": {"mount": {"position": {"z": 0.4}}, "max_range": 2.0}}]
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(scene, f)
    server = Server(binary["server"])
    try:
        cli(binary["cli"], server, "scene", "put", f.name)
        job_id = cli(binary["cli"], server, "plan", "--scene", "doors_sensors", "--time", "2s", "--seed", "1",
                     "--detach").strip()
        driver.get(f"{server.web}/jobs/{job_id}")
        wait_for("the job's end", lambda: driver.execute_script("return document.body.dataset.state") == "done")
        # Read in one step: the nodes and every view element with its node and sensor.
        drawn = wait_for("observation nodes", lambda: (d := driver.execute_script("""
          const map = document.getElementById('map');
          return {
            nodes: [...map.querySelectorAll('.obs-node')].map((c) => ({
              node: c.dataset.node, cx: Number(c.getAttribute('cx')), cy: Number(c.getAttribute('cy')) })),
            views: [...map.querySelectorAll('.view')].map((e) => ({
              node: e.dataset.node, sensor: e.dataset.sensor, tag: e.tagName.toLowerCase(),
              cx: Number(e.getAttribute('cx')), cy: Number(e.getAttribute('cy')), r: Number(e.getAttribute('r')),
              points: e.tagName.toLowerCase() === 'polygon' ? [...e.points].map((p) => [p.x, p.y]) : [] })),
          };""")) and d["nodes"] and d)
        for node in drawn["nodes"]:
            views = [v for v in drawn["views"] if v["node"] == node["node"]]
            assert sorted((v["sensor"], v["tag"]) for v in views) == [("front", "polygon"), ("lidar", "circle")], views
            wedge = next(v for v in views if v["tag"] == "polygon")
            circle = next(v for v in views if v["tag"] == "circle")
            assert abs(circle["cx"] - node["cx"]) < 0.01 and abs(circle["cy"] - node["cy"]) < 0.01, (circle, node)
            (x0, y0), (x1, y1) = wedge["points"][0], wedge["points"][1]
            edge = ((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5
            assert abs(circle["r"] / edge - 2.0 / 8.0) < 1e-3, (circle["r"], edge)
        os.makedirs(artefacts, exist_ok=True)
        driver.save_screenshot(os.path.join(artefacts, "web_view_sensors.png"))
        log(f"sensors: {len(drawn['nodes'])} observation nodes, each with the camera's wedge and the range circle")
    finally:
        server.stop()
        os.unlink(f.name)


def check_token(driver, binary):
    from selenium.webdriver.common.by import By

    token = "browser-test-token"
    with tempfile.NamedTemporaryFile("w", suffix=".tokens", delete=False) as f:
        f.write(token + "\n")
    server = Server(binary["server"], ["--token-file", f.name])
    try:
        for path in ("/api/jobs", "/api/scenes", "/api/jobs/x/events"):
            try:
                urllib.request.urlopen(server.web + path, timeout=5)
                raise AssertionError(f"{path} answered without the token")
            except urllib.error.HTTPError as e:
                assert e.code == 401, (path, e.code)
        request = urllib.request.Request(server.web + "/api/jobs", headers={"Authorization": "Bearer " + token})
        assert urllib.request.urlopen(request, timeout=5).status == 200
        driver.execute_script("sessionStorage.clear()")
        driver.get(server.web + "/")
        login = wait_for("the token form", lambda: (e := driver.find_element(By.ID, "login")).is_displayed() and e)
        assert not driver.find_element(By.ID, "content").is_displayed(), "data shown without a token"
        driver.find_element(By.ID, "login-token").send_keys(token)
        login.find_element(By.TAG_NAME, "button").click()
        wait_for("the page after signing in", lambda: driver.find_element(By.ID, "content").is_displayed()
                 and not driver.find_element(By.ID, "login").is_displayed())
        log("token-protected server: endpoints refuse without the token, the page asks for it")
    finally:
        server.stop()
        os.unlink(f.name)


def check_replica_job(driver, binary, source_dir):
    """A job another replica runs: B's page follows its row (no live events there) and cancels it."""
    from selenium.webdriver.common.by import By

    database = Postgres()
    if not database.url:
        log(f"replicas check skipped: {database.why}")
        return
    servers = []
    try:
        for _ in range(2):
            servers.append(Server(binary["server"], ["--database-url", database.url]))
        a, b = servers
        cli(binary["cli"], a, "scene", "put", os.path.join(source_dir, "scenes", "doors.json"))
        body = json.dumps({"stored": {"scene_id": "doors"}, "label": "replica-a",
                           "overrides": {"time_budget": 25, "seed": 11}}).encode()
        request = urllib.request.Request(a.web + "/api/jobs", data=body, method="POST",
                                         headers={"Content-Type": "application/json"})
        job_id = json.loads(urllib.request.urlopen(request, timeout=10).read())["job_id"]
        driver.get(f"{b.web}/jobs/{job_id}")
        wait_for("B's page following the job's row",
                 lambda: driver.execute_script("return document.body.dataset.follow") == "poll")
        tree = wait_for("the tree drawn on B's page", lambda: (t := drawn_tree(driver))["improvements"] >= 1 and t)
        assert len(tree["branches"]) == HYPOTHESES, tree["branches"]
        assert all(b["lines"] for b in tree["branches"]), "a hypothesis without a drawn branch"
        driver.find_element(By.ID, "cancel").click()
        wait_for("the cancelled state on B's page",
                 lambda: driver.execute_script("return document.body.dataset.state") == "cancelled")
        state = get_job(binary["cli"], a, job_id)["state"]
        assert state == "JOB_STATE_CANCELLED", state
        wait_for("B's page done with the row (it polls until it reads the final state)",
                 lambda: driver.execute_script("return document.body.dataset.follow") == "ended")
        errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "WARNING")
                  and not ("/events" in e["message"] and " 404 " in e["message"])]
        assert not errors, f"console errors on the replica's page: {errors}"
        log(f"replicas: A's job {job_id} drawn on B's page from its row, and cancelled there")
    finally:
        for server in servers:
            server.stop()
        database.stop()


def main():
    if len(sys.argv) != 5:
        print(__doc__)
        return 2
    binary = {"server": sys.argv[1], "cli": sys.argv[2]}
    source_dir, artefacts = sys.argv[3], sys.argv[4]
    started = time.time()
    driver = start_browser()
    try:
        check_live_job(driver, binary, source_dir, artefacts)
        check_sensor_views(driver, binary, source_dir, artefacts)
        errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "WARNING")]
        assert not errors, f"console errors on the job and list pages: {errors}"
        check_replica_job(driver, binary, source_dir)
        check_token(driver, binary)
        # There the browser logs the refused calls (401), as the server answers them; nothing else.
        errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE" and " 401 " not in e["message"]]
        assert not errors, f"console errors on the token-protected server: {errors}"
    finally:
        driver.quit()
    log(f"PASS in {time.time() - started:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
