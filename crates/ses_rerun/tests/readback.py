"""Reads an .rrd written by ses_rerun and prints, as JSON, what each entity holds.

Usage: python readback.py RECORDING.rrd

Needs rerun-sdk==0.36.3 (see ../install-readback.sh). Prints one JSON object:
  version      rerun-sdk's version
  recordings   number of recording stores in the file
  blueprints   number of blueprint stores in the file
  entities     {entity_path: {"rows", "static_rows", "chunks", "columns", "instances", "last",
               "class_labels"}} where "instances" sums, per component column
               ("Archetype:component"), the number of values over all rows (a list column's
               total length); "last" is, per temporal column, the number of values in its
               latest row (by sim_time, then row id); "class_labels" lists the labels of the
               entity's annotation contexts.
  timelines    names of the time lines seen
  blueprint_entities  entity paths of the blueprint stores (views, containers, eyes)
"""

import json
import sys

import pyarrow as pa
import pyarrow.compute as pc
import rerun
import rerun.experimental as rrx


def instances(column: pa.ChunkedArray | pa.Array) -> int:
    if isinstance(column, pa.ChunkedArray):
        return sum(instances(c) for c in column.chunks)
    if pa.types.is_list(column.type) or pa.types.is_large_list(column.type) or pa.types.is_fixed_size_list(column.type):
        lengths = pc.list_value_length(column)
        total = pc.sum(lengths).as_py()
        return int(total or 0)
    return len(column) - column.null_count


def row_lengths(column: pa.Array) -> list:
    """Values per row of a list column (None for a null row)."""
    if isinstance(column, pa.ChunkedArray):
        column = column.combine_chunks()
    lengths = pc.list_value_length(column).to_pylist()
    return lengths


def main() -> None:
    path = sys.argv[1]
    reader = rrx.RrdReader(path)
    entities: dict[str, dict] = {}
    timelines: set[str] = set()
    for chunk in reader.stream().to_chunks():
        name = str(chunk.entity_path).lstrip("/")
        entry = entities.setdefault(
            name,
            {"rows": 0, "static_rows": 0, "chunks": 0, "columns": [], "instances": {}, "last": {}, "class_labels": []},
        )
        entry["chunks"] += 1
        if chunk.is_static:
            entry["static_rows"] += chunk.num_rows
        else:
            entry["rows"] += chunk.num_rows
        timelines.update(chunk.timeline_names)
        batch = chunk.to_record_batch()
        names = batch.schema.names
        keys = None
        if not chunk.is_static and "sim_time" in names:
            times = batch.column(names.index("sim_time")).cast(pa.int64()).to_pylist()
            row_ids = batch.column(names.index("rerun.controls.RowId")).to_pylist()
            keys = list(zip(times, row_ids))
        for i, field in enumerate(batch.schema):
            if ":" not in field.name:
                continue
            if field.name not in entry["columns"]:
                entry["columns"].append(field.name)
            key = field.name + (" (static)" if chunk.is_static else "")
            column = batch.column(i)
            entry["instances"][key] = entry["instances"].get(key, 0) + instances(column)
            if keys is not None and pa.types.is_list(column.type):
                best = entry.setdefault("_last_key", {})
                for row_key, n in zip(keys, row_lengths(column)):
                    if n is not None and (field.name not in best or row_key > best[field.name]):
                        best[field.name] = row_key
                        entry["last"][field.name] = n
            if field.name == "AnnotationContext:context":
                for row in column.to_pylist():
                    for ctx in row or []:
                        for elem in ctx or []:
                            label = elem["class_description"]["info"]["label"]
                            if label is not None and label not in entry["class_labels"]:
                                entry["class_labels"].append(label)
    for entry in entities.values():
        entry.pop("_last_key", None)
    out = {
        "version": rerun.__version__,
        "recordings": len(reader.recordings()),
        "blueprints": len(reader.blueprints()),
        "entities": entities,
        "timelines": sorted(timelines),
        "blueprint_entities": sorted(
            {str(c.entity_path) for store in reader.blueprints() for c in reader.stream(store=store).to_chunks()}
        ),
    }
    print(json.dumps(out, sort_keys=True))


if __name__ == "__main__":
    main()
