#!/usr/bin/env python3
"""The web view's cost on a planning job: planner samples (iterations) per second of one doors
job with 0 and with N open job pages on the same job.

A "page" here is what a job page does on the wire: one Server-Sent Events stream of the job
(GET /api/jobs/ID/events) read and JSON-parsed as it comes. With --stalled the N pages never
read (a browser that hangs): the server must not slow down either way.

Each configuration runs --runs times (median reported), each run one job of --seconds on one
worker, seed fixed. Samples per second = the job's final iterations / its planning time, from
GetJob (pto job get --json).

Usage: web_view_bench.py PTO_SERVER PTO_CLI SCENE [--pages 20] [--seconds 5] [--runs 3]
"""

import argparse
import json
import os
import re
import socket
import statistics
import subprocess
import threading
import time
import urllib.parse


def start_server(binary):
    process = subprocess.Popen(
        [binary, "--listen", "127.0.0.1:0", "--web-address", "127.0.0.1:0", "--workers", "1",
         "--web-max-connections", "64", "--log-level", "warn"],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    grpc = web = None
    while grpc is None or web is None:
        line = process.stdout.readline()
        if not line:
            raise RuntimeError("pto-server exited")
        if m := re.match(r"pto-server listening on (\S+)", line):
            grpc = m.group(1)
        if m := re.match(r"web view on (\S+)", line):
            web = m.group(1).rstrip("/")
    return process, grpc, web


def cli(binary, server, *args):
    return subprocess.run([binary, "--server", server, *args], check=True, capture_output=True,
                          text=True, timeout=60).stdout


class Page(threading.Thread):
    """One job page's event stream: read and parsed (or, stalled, opened and never read)."""

    def __init__(self, web, job_id, stalled):
        super().__init__(daemon=True)
        url = urllib.parse.urlparse(web)
        self.sock = socket.create_connection((url.hostname, url.port))
        self.sock.sendall(f"GET /api/jobs/{job_id}/events HTTP/1.1\r\nHost: x\r\n\r\n".encode())
        self.stalled = stalled
        self.events = 0
        self.bytes = 0

    def run(self):
        if self.stalled:
            return
        buffer = b""
        while True:
            data = self.sock.recv(65536)
            if not data:
                return
            self.bytes += len(data)
            buffer += data
            while b"\n\n" in buffer:
                block, buffer = buffer.split(b"\n\n", 1)
                for line in block.split(b"\n"):
                    if line.startswith(b"data: "):
                        json.loads(line[6:])
                        self.events += 1


def one_run(args, pages, stalled):
    process, grpc, web = start_server(args.server)
    try:
        cli(args.cli, grpc, "scene", "put", args.scene, "--id", "bench")
        # Held in the queue behind a blocker until every page is open, so all of it is watched.
        blocker = cli(args.cli, grpc, "plan", "--scene", "bench", "--time", "60s", "--detach").strip()
        job = cli(args.cli, grpc, "plan", "--scene", "bench", "--time", f"{args.seconds}s", "--seed", "5",
                  "--detach").strip()
        opened = [Page(web, job, stalled) for _ in range(pages)]
        for p in opened:
            p.start()
        time.sleep(0.5)
        cli(args.cli, grpc, "job", "cancel", blocker)
        while json.loads(cli(args.cli, grpc, "job", "get", job, "--json"))["state"] not in (
                "JOB_STATE_DONE", "JOB_STATE_CANCELLED", "JOB_STATE_FAILED"):
            time.sleep(0.2)
        final = json.loads(cli(args.cli, grpc, "job", "get", job, "--json"))
        progress = final["progress"]
        rate = int(progress["iterations"]) / progress["elapsed"]
        events = sum(p.events for p in opened)
        for p in opened:
            p.sock.close()
        # The whole server's CPU time (planner, gRPC, web view threads), seconds.
        fields = open(f"/proc/{process.pid}/stat").read().rsplit(")", 1)[1].split()
        cpu = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        return rate, events, cpu
    finally:
        process.terminate()
        process.wait(10)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("server")
    parser.add_argument("cli")
    parser.add_argument("scene")
    parser.add_argument("--pages", type=int, default=20)
    parser.add_argument("--seconds", type=float, default=5)
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    configurations = [("0 pages", 0, False), (f"{args.pages} pages", args.pages, False),
                      (f"{args.pages} stalled pages", args.pages, True)]
    results = {name: [] for name, _, _ in configurations}
    events = {name: [] for name, _, _ in configurations}
    cpus = {name: [] for name, _, _ in configurations}
    for run in range(args.runs):  # interleaved, so that drifts of the machine hit all alike
        for name, pages, stalled in configurations:
            rate, count, cpu = one_run(args, pages, stalled)
            results[name].append(rate)
            events[name].append(count)
            cpus[name].append(cpu)
            print(f"run {run + 1} {name}: {rate:.0f} samples/s, {count} events read, "
                  f"server CPU {cpu:.2f} s", flush=True)
    print(f"\n| configuration | samples/s, median of {args.runs} | runs | events read by the pages | "
          "server CPU s per run |")
    print("|---|---|---|---|---|")
    for name, _, _ in configurations:
        print(f"| {name} | {statistics.median(results[name]):.0f} | "
              f"{', '.join(f'{r:.0f}' for r in results[name])} | {statistics.median(events[name]):.0f} | "
              f"{statistics.median(cpus[name]):.2f} |")


if __name__ == "__main__":
    main()
