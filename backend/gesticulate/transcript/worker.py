"""A recognition worker process (see recognize._decode_in_workers).

argv[1]: the decoder options as JSON; stdin: pickled jobs; stdout: pickled words per job.
"""

from __future__ import annotations

import json
import pickle
import sys

from gesticulate.transcript.recognize import decode_jobs, make_decoder


def main() -> None:
    decoder = make_decoder(json.loads(sys.argv[1]))
    jobs = pickle.loads(sys.stdin.buffer.read())
    sys.stdout.buffer.write(pickle.dumps(decode_jobs(decoder, jobs)))
    sys.stdout.buffer.flush()


if __name__ == "__main__":
    main()
