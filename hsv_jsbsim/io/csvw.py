"""CSV on the Web (W3C CSVW) metadata sidecars: ``<file>.csv-metadata.json``.

A CSV file for every reader is a header row and data, nothing else; what it means (units, long
names, the dataset's attributes, which columns are the grid) goes beside it, in the JSON-LD
metadata document of the W3C *Metadata Vocabulary for Tabular Data* (CSVW, W3C Recommendation
2015-12-17, https://www.w3.org/TR/tabular-metadata/), at the name CSVW processors look for first
(``{+url}-metadata.json``, *Model for Tabular Data* section 5.2).

Layout written by :func:`table_metadata` (only CSVW properties and common properties with the
prefixes of the CSVW context, ``dc:`` Dublin Core terms and ``schema:`` schema.org, plus two
absolute-IRI properties of this package under :data:`NS`)::

    {"@context": "http://www.w3.org/ns/csvw",
     "url": "aero.csv",
     "dc:title": "...", "dc:description": "...", "dc:creator": "hsv_jsbsim 0.2.0",
     "tableSchema": {
        "columns": [{"name": "alpha_deg", "titles": "alpha_deg", "datatype": "double",
                     "required": true, "dc:description": "angle of attack",
                     "schema:unitText": "deg", "urn:x-hsv-jsbsim:variable": "alpha"}, ...,
                    {"name": "Cl_p_per_rad", ..., "urn:x-hsv-jsbsim:variable": "Cl_p",
                     "urn:x-hsv-jsbsim:dims": ["mach", "alpha", "beta"]}],
        "primaryKey": ["mach", "alpha_deg", ...]},
     "notes": [{"@type": "schema:PropertyValue", "schema:name": "s_ref_m2", "schema:value": 1.5879}, ...]}

``notes`` carries the dataset attributes, one ``schema:PropertyValue`` each; an ordered list is a
JSON-LD ``{"@list": [...]}``, a mapping is JSON text with ``schema:encodingFormat``
``application/json``, ``None`` is a PropertyValue without a value.
"""

from __future__ import annotations

import json
from pathlib import Path

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.jsonsafe import to_jsonable

__all__ = ["CONTEXT", "NS", "metadata_path", "column", "table_metadata", "attrs_from_notes", "read_metadata"]

#: The JSON-LD context of every CSVW metadata document.
CONTEXT = "http://www.w3.org/ns/csvw"

#: IRI prefix of this package's two column properties: ``variable`` (the dataset's name of the
#: column, e.g. ``alpha`` for ``alpha_deg``) and ``dims`` (the dims a value column depends on).
NS = "urn:x-hsv-jsbsim:"


def metadata_path(csv_path) -> Path:
    """The sidecar of ``csv_path``: ``aero.csv`` -> ``aero.csv-metadata.json``."""
    path = Path(csv_path)
    return path.with_name(path.name + "-metadata.json")


def column(name: str, *, units: str, long_name: str, variable: str, dims=None, datatype: str = "double") -> dict:
    """One ``tableSchema.columns`` entry: CSVW ``name``/``titles``/``datatype``/``required``,
    ``dc:description`` (the long name), ``schema:unitText`` (the units, UDUNITS-like text)."""
    col = {
        "name": name,
        "titles": name,
        "datatype": datatype,
        "required": True,
        "dc:description": long_name,
        "schema:unitText": units,
        NS + "variable": variable,
    }
    if dims is not None:
        col[NS + "dims"] = list(dims)
    return col


def _note(key: str, value) -> dict:
    note: dict[str, object] = {"@type": "schema:PropertyValue", "schema:name": str(key)}
    if value is None:
        return note
    if isinstance(value, dict):
        note.update({"schema:value": json.dumps(value), "schema:encodingFormat": "application/json"})
    elif isinstance(value, list):
        note["schema:value"] = {"@list": value}
    else:
        note["schema:value"] = value
    return note


def table_metadata(
    url: str, columns: list[dict], primary_key: list[str], *, title: str, description: str, creator: str, attrs: dict
) -> dict:
    """The CSVW metadata document of one table (see the module docstring for the layout)."""
    return {
        "@context": CONTEXT,
        "url": url,
        "dc:title": title,
        "dc:description": description,
        "dc:creator": creator,
        "tableSchema": {"columns": columns, "primaryKey": list(primary_key)},
        "notes": [_note(k, v) for k, v in to_jsonable(attrs).items()],
    }


def attrs_from_notes(notes) -> dict:
    """The dataset attributes back from the ``notes`` written by :func:`table_metadata`."""
    attrs = {}
    for note in notes or []:
        if not isinstance(note, dict) or "schema:name" not in note:
            continue
        value = note.get("schema:value")
        if isinstance(value, dict) and "@list" in value:
            value = list(value["@list"])
        elif note.get("schema:encodingFormat") == "application/json" and isinstance(value, str):
            value = json.loads(value)
        attrs[note["schema:name"]] = value
    return attrs


def read_metadata(path, csv_columns=None) -> dict:
    """Read and check a CSVW sidecar: JSON, the CSVW ``@context``, ``tableSchema.columns`` each
    with a ``name``; with ``csv_columns`` (the CSV's header row), the same names in the same order
    (CSVW requires the header to match the schema). InputError naming what is wrong."""
    path = Path(path)
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InputError(f"CSVW metadata {str(path)!r} is not valid JSON: {exc}") from None
    context = meta.get("@context") if isinstance(meta, dict) else None
    if context != CONTEXT and not (isinstance(context, list) and context and context[0] == CONTEXT):
        raise InputError(f"{str(path)!r} is not CSVW metadata (its @context is {context!r}, not {CONTEXT!r})")
    columns = meta.get("tableSchema", {}).get("columns")
    if not isinstance(columns, list) or not all(isinstance(c, dict) and "name" in c for c in columns):
        raise InputError(f"CSVW metadata {str(path)!r} has no tableSchema.columns with names")
    if csv_columns is not None:
        names = [c["name"] for c in columns]
        if list(csv_columns) != names:
            raise InputError(
                f"the CSV header {list(csv_columns)} does not match the columns of its CSVW "
                f"metadata {str(path)!r}: {names}"
            )
    return meta
