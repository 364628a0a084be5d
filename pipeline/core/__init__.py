"""The pieces every stage shares: atomic writes, ids, table schemas, params and typed settings, the command line,
the executor, cameras, rotations, the restricted unpickler, shards, rejects, meshes and rendered views."""
