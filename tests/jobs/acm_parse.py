#!/usr/bin/env python3
"""Independent check of a spinaxis ACM with the PyPI `ccsds-ndm-py` library (Jochim Maene,
ccsds-ndm-py 0.0.9, a CCSDS NDM KVN/XML parser that reads the ADM v2 ACM). The other
parser of the AEM check, PyPI ccsds-ndm 3.1.1, reads no ACM in KVN: it dispatches the ACM
as a flat message without META_START/COV_START blocks and fails even on its own output.
Both packages install a module named `ccsds_ndm`, so this one runs in its own Python.

Usage: acm_parse.py FILE.acm
Exit 0: parsed; prints JSON {header, metadata, covariances} on stdout.
Exit 3: ccsds-ndm-py is not installed for this Python (tests/jobs/acm.rs then fails under
        scripts/test, and outside it skips, saying so on the terminal).
Exit 1: the parser rejected the file (message on stderr).
"""
import json
import sys

try:
    import ccsds_ndm
    from_file = ccsds_ndm.from_file
    Acm = ccsds_ndm.Acm
except (ImportError, AttributeError) as exc:  # absent, or the other package of that name
    print(f"ccsds-ndm-py not importable: {exc}", file=sys.stderr)
    sys.exit(3)


def main():
    try:
        acm = from_file(sys.argv[1])
    except Exception as exc:  # noqa: BLE001 - any parse failure is a rejection
        print(f"rejected: {type(exc).__name__}: {exc}", file=sys.stderr)
        sys.exit(1)
    if not isinstance(acm, Acm):
        print(f"rejected: parsed as {type(acm).__name__}, not an ACM", file=sys.stderr)
        sys.exit(1)
    seg = acm.segment
    m = seg.metadata
    out = {
        "header": {"originator": acm.header.originator, "message_id": acm.header.message_id},
        "metadata": {
            "object_name": m.object_name,
            "international_designator": m.international_designator,
            "catalog_name": m.catalog_name,
            "object_designator": m.object_designator,
            "center_name": m.center_name,
            "time_system": m.time_system,
            "epoch_tzero": str(m.epoch_tzero),
            "acm_data_elements": m.acm_data_elements,
            "start_time": str(m.start_time),
            "stop_time": str(m.stop_time),
        },
        "covariances": [
            {
                "cov_basis": str(c.cov_basis),
                "cov_ref_frame": str(c.cov_ref_frame),
                "cov_type": str(c.cov_type),
                "lines": [list(map(float, line)) for line in c.cov_lines],
            }
            for c in seg.data.cov
        ],
    }
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
