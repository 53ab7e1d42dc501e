"""A fake UR controller on loopback, for tests and benchmarks: no robot needed.

It serves the Dashboard text protocol (127.0.0.1:29999) and RTDE (127.0.0.1:30004) as
ur_rtde expects them, over a simulated arm running a pendant-like program. Run it as a
**separate process** (``python -m reachflow_ur.fake --config FILE``): ur_rtde's receive
interface holds the GIL while it waits for its first data package, so a fake in the
same process would never send it. :class:`reachflow_ur.fake.process.FakeController`
starts, kills and restarts one from Python.

It is a test double, not a simulator of the real controller's timing or safety system.
"""
