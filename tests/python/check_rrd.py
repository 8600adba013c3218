#!/usr/bin/env python3
"""Reads a chimney .rrd with the official Rerun SDK (rerun-sdk==0.36.3) and prints, as
JSON, every entity with its number of rows (non-static) and whether it has static data,
its components, and the recording's properties (`/__properties...`: column -> text).

Usage: check_rrd.py out.rrd
"""
import json
import sys
from collections import defaultdict

from rerun.experimental import RrdReader

reader = RrdReader(sys.argv[1])
rows = defaultdict(int)
static = set()
components = defaultdict(set)
properties = defaultdict(dict)
for chunk in reader.stream():
    path = str(chunk.entity_path)
    if chunk.is_static:
        static.add(path)
        if path.startswith("/__properties"):
            batch = chunk.to_record_batch()
            for name, column in zip(batch.schema.names, batch.columns):
                value = column.to_pylist()[-1]
                if isinstance(value, list) and value and isinstance(value[0], str):
                    properties[path][name] = value[0]
    else:
        rows[path] += chunk.num_rows
schema = reader.store().schema()
for ent in schema.entity_paths():
    for col in schema.columns_for(entity_path=ent):
        components[str(ent)].add(str(col.component))
json.dump({"rows": rows, "static": sorted(static), "components": {k: sorted(v) for k, v in components.items()}, "properties": properties}, sys.stdout)
