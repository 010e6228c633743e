"""The results documents the docs render (biped.outputs.results_document), one shape for benchmarks and research."""

import json
import os

from biped.outputs import command_line, results_document


def test_the_command_line_drops_where_the_result_was_written():
    assert command_line("benchmarks/rollout.py", ["--repeats", "5", "--json-out", "d/r.json"], drop="--json-out") == \
        "python benchmarks/rollout.py --repeats 5"  # fmt: skip
    assert command_line("research/gaits.py", ["referee", "a b", "--out=x.json"], drop="--out") == \
        "python research/gaits.py referee 'a b'"  # fmt: skip


def test_a_results_document_records_its_provenance():
    doc = results_document({"ms": 1.5}, command="python x.py")
    assert doc["command"] == "python x.py" and doc["result"] == {"ms": 1.5}
    assert doc["cpus"] == os.cpu_count() and len(doc["load_average"]) == 3 and doc["measured"].endswith(" UTC")
    assert isinstance(doc["biped_version"], str) and json.loads(json.dumps(doc)) == doc
