"""How a case's NLPs are started and solved: one stage on one mesh (`stage`), the coarse meshes
and the multibody's mesh ladder that start the fine one (`continuation`)."""
