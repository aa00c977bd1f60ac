#!/usr/bin/env python3
"""Independent check of a spinaxis AEM with the PyPI `ccsds-ndm` library (Egemen Imre,
ccsds-ndm 3.x, which reads ADM v2 KVN into the NDM/XML 4.0 data model).

Usage: aem_parse.py FILE.aem [FILE.aem ...]
Exit 0: all parsed; prints one JSON line {header, metadata, states} per file on stdout.
Exit 3: the `ccsds_ndm` package is not installed (tests/jobs/aem.rs then fails under
        scripts/test, and outside it skips, saying so on the terminal).
Exit 1: the parser rejected the file or a required element is missing (message on stderr).
"""
import dataclasses
import json
import sys

try:
    from ccsds_ndm.ndm_io import NdmIo
except ImportError as exc:  # parser absent
    print(f"ccsds_ndm not importable: {exc}", file=sys.stderr)
    sys.exit(3)


def missing_required(obj, path="aem"):
    """Paths of dataclass fields marked required in the CCSDS schema model but left None."""
    out = []
    if dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if f.metadata.get("required") and value is None:
                out.append(f"{path}.{f.name}")
            out.extend(missing_required(value, f"{path}.{f.name}"))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out.extend(missing_required(v, f"{path}[{i}]"))
    return out


def main():
    for path in sys.argv[1:]:
        parse(path)


def parse(path):
    try:
        aem = NdmIo().from_path(path)
    except Exception as exc:  # noqa: BLE001 - any parse failure is a rejection
        print(f"{path}: rejected: {type(exc).__name__}: {exc}", file=sys.stderr)
        sys.exit(1)
    if type(aem).__name__ != "Aem":
        print(f"{path}: rejected: parsed as {type(aem).__name__}, not an AEM", file=sys.stderr)
        sys.exit(1)
    missing = missing_required(aem)
    if missing:
        print(f"{path}: rejected: required elements missing: " + ", ".join(missing), file=sys.stderr)
        sys.exit(1)
    if len(aem.body.segment) != 1:
        print(f"{path}: rejected: expected one segment", file=sys.stderr)
        sys.exit(1)
    seg = aem.body.segment[0]
    m = seg.metadata
    states = []
    for st in seg.data.attitude_state:
        if st.spin is None:
            print(f"{path}: rejected: a data line is not a SPIN state", file=sys.stderr)
            sys.exit(1)
        s = st.spin
        states.append([s.epoch, s.spin_alpha.value, s.spin_delta.value, s.spin_angle.value, s.spin_angle_vel.value])
    print(json.dumps({
        "version": aem.version,
        "header": {"creation_date": aem.header.creation_date, "originator": aem.header.originator,
                   "message_id": aem.header.message_id},
        "metadata": {"object_name": m.object_name, "object_id": m.object_id, "center_name": m.center_name,
                     "ref_frame_a": m.ref_frame_a, "ref_frame_b": m.ref_frame_b, "time_system": m.time_system,
                     "start_time": m.start_time, "stop_time": m.stop_time,
                     "attitude_type": m.attitude_type.value},
        "states": states,
    }))


if __name__ == "__main__":
    main()
