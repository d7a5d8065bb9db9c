"""The shared building blocks, each with one owner: every op (and the CLI, never refs/) uses these
instead of building its own.

    geometry   face geometry: Newell vectors, areas, unit normals, signed volume
    topology   edges between positions, boundary / non-manifold counts, components, the info report
    rows       unique rows, welding keys (exact, tolerance, angle), unit rows  (native: _rows.pyx)
    native     the one loader of compiled modules
"""
