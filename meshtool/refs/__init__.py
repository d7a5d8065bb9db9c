"""Adapters to the reference libraries (libigl, pyvista, manifold3d, trimesh, scikit-image,
mapbox_earcut) used by --crosscheck, the tests and the benchmarks. Imported lazily, never at start-up."""
