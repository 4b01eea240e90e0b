"""Print the Markdown table of an FMU's variables from its model description.

Usage: python scripts/variables_table.py modelDescription/MfoscPlanar2R.xml
The tables of docs/variables.md are this script's output: scripts/update_variable_tables.py
writes them there, and tests/test_readme.py checks that they are current.
"""
import re
import sys

from fmpy import read_model_description


def table(path):
    md = read_model_description(path)
    # Group structured names a[1], a[2], ... into one row a[1..n].
    rows, index = [], {}
    for v in md.modelVariables:
        m = re.fullmatch(r"(.+)\[(\d+)\]", v.name)
        base = m.group(1) if m else v.name
        start = "" if v.start is None else str(v.start)
        if v.declaredType is not None and v.type == "Enumeration":
            items = {str(i.value): i.name for i in v.declaredType.items}
            start = items.get(start, start)
        if base in index and m:
            row = rows[index[base]]
            row["n"] += 1
            row["vr_last"] = v.valueReference
            if start not in row["starts"]:
                row["starts"].append(start)
            continue
        index[base] = len(rows)
        rows.append({"name": base, "array": bool(m), "n": 1, "vr": v.valueReference, "vr_last": v.valueReference,
                     "causality": v.causality, "variability": v.variability, "type": v.type,
                     "starts": [start], "unit": v.unit or "", "description": (v.description or "").replace("|", "\\|")})
    out = ["| name | value references | causality | variability | type | start | unit | description |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        name = f"{r['name']}[1..{r['n']}]" if r["array"] else r["name"]
        vrs = f"{r['vr']}..{r['vr_last']}" if r["array"] else str(r["vr"])
        out.append(f"| `{name}` | {vrs} | {r['causality']} | {r['variability']} | {r['type']} | "
                   f"{', '.join(r['starts'])} | {r['unit']} | {r['description']} |")
    return "\n".join(out)


if __name__ == "__main__":
    print(table(sys.argv[1]))
