"""The algorithms, one module per job, built on meshtool.core. Ops take arrays or a Mesh and return a
Mesh or a dict; they never parse options, read files or print (warnings go through
meshtool.errors.warn)."""
