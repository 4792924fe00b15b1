"""The domain model: parts and their catalogs, designs, tasks and their targets,
objectives, meshes, and the poses they are given in. Values here are immutable and know
nothing of how an arm moves."""
