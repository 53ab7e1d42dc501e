"""The zenoh plugin over loopback: sample latency, replay throughput, monitor CPU.

Figures printed, each beside a plain reference measured in the same run:

1. **Latency** from ``put`` on the publisher to the receiving run's tracker (the
   ``hand`` event the tracker emits for the sample), at 30 Hz and 300 Hz, p50 and p99.
   The publisher is a process of its own that sends samples in the wire format with
   the publisher settings ``reachflow publish`` uses (reliable, BLOCK) and records when
   it sent each (CLOCK_MONOTONIC, shared by the processes of one machine); the receiver
   is a real run with the ``zenoh`` sensor (``clock: wall``). Reference: the same
   samples to a bare Zenoh subscriber in the receiving process (the transport's floor).
2. **Throughput** of a positions replay (the demo bench, 10 minutes of operator time)
   split over Zenoh (``reachflow publish`` in its own process, the run here) against
   the same replay in one process, as a share of the one-process speed (goal >= 50 %).
3. **Monitor CPU** with 20 workcells each sending hand events at 30 Hz (and an area,
   a prediction and a robot event every second), with one page connected by
   server-sent events, as a share of one core over 20 s (goal < 10 %). Reference: the
   same monitor idle.

Run: ``python benchmarks/bench_zenoh.py`` (``make bench`` runs every benchmark).
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from pathlib import Path
from typing import Any

from reachflow import hookimpl
from reachflow.host import load_host
from reachflow.run import Run, RunOptions
from reachflow.simulate import simulate_session, write_csv
from reachflow.workcell import load_workcell

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "plugins" / "zenoh" / "tests" / "data" / "bench.yaml"
LATENCY_S = 10.0
REPLAY_S = 600.0
MONITOR_WORKCELLS = 20
MONITOR_S = 20.0
PYTHON = sys.executable

PUBLISHER = r'''
import json, sys, time, zenoh
from reachflow.api import HandSample
from reachflow_zenoh.wire import encode_sample, encode_end
port, rate, seconds, out = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
c = zenoh.Config()
c.insert_json5("mode", '"peer"'); c.insert_json5("scouting/multicast/enabled", "false")
c.insert_json5("listen/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
s = zenoh.open(c)
p = s.declare_publisher("bench/hand", congestion_control=zenoh.CongestionControl.BLOCK,
                        reliability=zenoh.Reliability.RELIABLE)
while not p.matching_status.matching: time.sleep(0.01)
time.sleep(1.0)  # both subscribers (the run's and the reference's) declared
sent, n, start = [], int(rate * seconds), time.monotonic()
for i in range(n):
    due = start + i / rate
    while time.monotonic() < due: time.sleep(max(0.0, min(due - time.monotonic(), 0.002)))
    sent.append(time.monotonic())
    p.put(encode_sample(HandSample(i / rate, (0.3, 0.0, 0.8), 1.0), i, "wall"))
p.put(encode_end(n / rate, n, "wall", "data ended"))
time.sleep(0.5)
json.dump(sent, open(out, "w")); s.close()
'''

FLOOD = r'''
import json, sys, time, zenoh
port, cells, seconds = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
c = zenoh.Config()
c.insert_json5("mode", '"peer"'); c.insert_json5("scouting/multicast/enabled", "false")
c.insert_json5("connect/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
s = zenoh.open(c)
time.sleep(1.0)
start, tick = time.monotonic(), 0
while time.monotonic() - start < seconds:
    t = tick / 30
    for k in range(cells):
        base = f"reachflow/cell-{k:02d}/events/"
        s.put(base + "hand", json.dumps({"t": t, "type": "hand",
              "position": [0.3 + 0.2 * ((tick % 60) / 60), 0.01 * k, 0.8], "confidence": 1.0}))
        if tick % 30 == k % 30:
            s.put(base + "area", json.dumps({"t": t, "type": "area", "area": "N",
                  "left": None, "left_t": None}))
            s.put(base + "prediction", json.dumps({"t": t, "type": "prediction", "origin": "N",
                  "target": "QC1", "scores": {"QC1": 0.8, "QC2": 0.2}, "eta_s": 0.4}))
            s.put(base + "robot", json.dumps({"t": t, "type": "robot", "state": "moving",
                  "target": "qc1_in", "reason": "task", "motion": "in_to_qc1"}))
    tick += 1
    time.sleep(max(0.0, start + tick / 30 - time.monotonic()))
s.close()
'''


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def pct(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q / 100 * len(ordered)))]


class HandTimes:
    """Observer: when the tracker emitted each ``hand`` event (monotonic)."""

    def __init__(self) -> None:
        self.times: list[float] = []

    @hookimpl
    def reachflow_event(self, event: dict[str, Any]) -> None:
        if event["type"] == "hand":
            self.times.append(time.monotonic())


def latency(folder: Path, host: Any, rate: float) -> None:
    import zenoh

    port = free_port()
    out = folder / f"sent-{rate:g}.json"
    workcell_path = folder / f"latency-{rate:g}.yaml"
    text = BENCH.read_text().replace(
        "sensor: {type: replay, positions: session.csv}",
        "sensor: {type: zenoh, key: bench/hand, clock: wall, "
        f'connect: ["tcp/127.0.0.1:{port}"]}}',
    )
    workcell_path.write_text(text)
    workcell = load_workcell(workcell_path, host)
    publisher = subprocess.Popen(
        [PYTHON, "-c", PUBLISHER, str(port), str(rate), str(LATENCY_S), str(out)]
    )
    reference: list[float] = []
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("connect/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
    bare = zenoh.open(config)
    reference_seq: list[int] = []

    def bare_sample(sample: Any) -> None:
        reference.append(time.monotonic())
        reference_seq.append(json.loads(sample.payload.to_bytes()).get("seq", -1))

    subscriber = bare.declare_subscriber("bench/hand", bare_sample)
    observer = HandTimes()
    Run(workcell, host, RunOptions(save_library=False, use_library_file=False,
                                   observers=[observer])).execute()
    publisher.wait()
    subscriber.undeclare()
    bare.close()
    sent = json.loads(out.read_text())
    tracker = [(r - s) * 1e3 for r, s in zip(observer.times, sent, strict=False)]
    floor = [(r - sent[q]) * 1e3 for r, q in zip(reference, reference_seq, strict=True)
             if 0 <= q < len(sent)]
    reached = len(observer.times)
    print(f"latency at {rate:g} Hz ({len(sent)} samples, {reached} reached the tracker):"
          f" to the tracker p50 {pct(tracker, 50):.2f} ms, p99 {pct(tracker, 99):.2f} ms;"
          f" bare zenoh subscriber p50 {pct(floor, 50):.2f} ms, p99 {pct(floor, 99):.2f} ms")


def throughput(folder: Path, host: Any) -> None:
    base = load_workcell(BENCH, host)
    reaches = int(REPLAY_S / 2.0)
    session = simulate_session(base.areas, reaches, rng=11)
    write_csv(folder / "session.csv", session)
    duration = float(session.times[-1] - session.times[0])
    one = folder / "bench.yaml"
    one.write_text(BENCH.read_text())
    options = RunOptions(save_library=False, use_library_file=False)
    port = free_port()
    receiver = folder / "receiver.yaml"
    receiver.write_text(BENCH.read_text().replace(
        "sensor: {type: replay, positions: session.csv}",
        f'sensor: {{type: zenoh, listen: ["tcp/127.0.0.1:{port}"]}}',
    ))
    one_times, split_times = [], []
    for _ in range(2):  # interleaved, best of two each: the machine is shared
        start = time.perf_counter()
        alone = Run(load_workcell(one, host), host, options).execute()
        one_times.append(time.perf_counter() - start)
        publisher = subprocess.Popen(
            [PYTHON, "-m", "reachflow", "publish", str(one), "--connect",
             f"tcp/127.0.0.1:{port}", "--wait-subscriber", "60"], stdout=subprocess.DEVNULL,
        )
        time.sleep(3.0)  # the publisher's imports and sensor, before the clock starts here
        start = time.perf_counter()
        split = Run(load_workcell(receiver, host), host, options).execute()
        split_times.append(time.perf_counter() - start)
        publisher.wait()
    one_s, split_s = min(one_times), min(split_times)
    same = alone["samples"] == split["samples"] and alone["stops"] == split["stops"]
    print(f"replay of {duration / 60:.1f} min ({alone['samples']} samples): one process "
          f"{one_s:.2f} s ({duration / one_s:.0f}x real time); over zenoh {split_s:.2f} s "
          f"({duration / split_s:.0f}x); zenoh at {one_s / split_s * 100:.0f} % of one process "
          f"(goal >= 50 %); same samples and stops: {same}")


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def monitor_cpu() -> None:
    port = free_port()
    monitor = subprocess.Popen(
        [PYTHON, "-m", "reachflow", "monitor", "--listen", f"tcp/127.0.0.1:{port}",
         "--http", "127.0.0.1:0"], stdout=subprocess.PIPE, text=True,
    )
    assert monitor.stdout is not None
    url = monitor.stdout.readline().split()[1].rstrip("/")
    received = [0]

    def page() -> None:  # what a browser's EventSource reads
        with urllib.request.urlopen(url + "/api/events", timeout=60) as stream:
            for line in stream:
                if line.startswith(b"data:"):
                    received[0] += 1

    threading.Thread(target=page, daemon=True).start()
    time.sleep(2.0)
    idle0 = cpu_seconds(monitor.pid)
    time.sleep(5.0)
    idle = (cpu_seconds(monitor.pid) - idle0) / 5.0
    flood = subprocess.Popen([PYTHON, "-c", FLOOD, str(port), str(MONITOR_WORKCELLS),
                              str(MONITOR_S + 2)])
    time.sleep(2.0)
    busy0, pushed0 = cpu_seconds(monitor.pid), received[0]
    time.sleep(MONITOR_S)
    busy = (cpu_seconds(monitor.pid) - busy0) / MONITOR_S
    pushed = received[0] - pushed0
    flood.wait()
    state = json.loads(urllib.request.urlopen(url + "/api/state", timeout=10).read())
    counters = json.loads(urllib.request.urlopen(url + "/api/counters", timeout=10).read())
    monitor.send_signal(2)
    monitor.wait(10)
    print(f"monitor with {MONITOR_WORKCELLS} workcells at 30 Hz: {busy * 100:.1f} % of a core "
          f"(goal < 10 %), idle {idle * 100:.1f} %; {counters['accepted']} messages accepted, "
          f"{pushed / MONITOR_S:.1f} pushes/s to the page, {len(state['workcells'])} cards")


def main() -> None:
    host = load_host()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for rate in (30.0, 300.0):
            latency(folder, host, rate)
        throughput(folder, host)
    monitor_cpu()


if __name__ == "__main__":
    main()
