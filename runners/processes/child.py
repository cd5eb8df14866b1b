"""`python -m runners.processes.child PAYLOAD.json ROW.json`: one run in a fresh interpreter
(the Dask path)."""

import json
import sys
from pathlib import Path


class _FileConnection:
    """What child_main sends its row to: here a JSON file, written once complete."""

    def __init__(self, path: Path):
        self.path = path

    def send(self, row: dict) -> None:
        # NaN stays NaN (Python's json writes and reads it): the row must be the one a forked
        # run sends, so a run's stored result does not depend on the backend that made it
        temp = self.path.with_suffix(".tmp")
        temp.write_text(json.dumps(row, default=str))
        temp.replace(self.path)

    def close(self) -> None:
        pass


def main() -> None:
    from runners.steps.execute import child_main
    from runners.steps.payload import RunPayload

    payload = RunPayload.from_json(json.loads(Path(sys.argv[1]).read_text()))
    child_main(payload, _FileConnection(Path(sys.argv[2])))


if __name__ == "__main__":
    main()
