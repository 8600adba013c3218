#!/usr/bin/env python3
"""Reads a chimney .rrd with the official Rerun SDK (rerun-sdk==0.36.3) and prints, as
JSON, every entity with its number of rows (non-static) and whether it has static data.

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
for chunk in reader.stream():
    path = str(chunk.entity_path)
    if chunk.is_static:
        static.add(path)
    else:
        rows[path] += chunk.num_rows
schema = reader.store().schema()
for ent in schema.entity_paths():
    for col in schema.columns_for(entity_path=ent):
        components[str(ent)].add(str(col.component))
json.dump({"rows": rows, "static": sorted(static), "components": {k: sorted(v) for k, v in components.items()}}, sys.stdout)
