"""``reachflow monitor``: a live, read-only web page of every workcell on a Zenoh network.

- :mod:`.state`: the workcells' state, built from their events (pure, no I/O);
- :mod:`.server`: the starlette app (the page, ``/api/state``, server-sent events);
- :mod:`.command`: the command line, the Zenoh subscriber and the uvicorn server.
"""
