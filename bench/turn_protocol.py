"""The server side of the turn-taking protocol of common.TurnServer: print
"TURN READY <json>", answer each stdin line "run K" with "TURN <seconds>" for
K steps (timed here, in the stepping process), and "quit" with
"TURN DONE <json>". Standard library only: the lbmpy peer runs it in its own venv."""
import json
import sys
import time


def serve(step, ready, done):
    """step(k) advances k steps; ready: JSON-able facts; done(): the closing JSON."""
    print("TURN READY " + json.dumps(ready), flush=True)
    for line in sys.stdin:
        words = line.split()
        if words[:1] == ["run"]:
            t0 = time.perf_counter()
            step(int(words[1]))
            print(f"TURN {time.perf_counter() - t0!r}", flush=True)
        elif words[:1] == ["quit"]:
            break
    print("TURN DONE " + json.dumps(done()), flush=True)
