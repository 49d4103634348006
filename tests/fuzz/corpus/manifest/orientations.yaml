format: tsm-dataset
version: 1
query_names: [h]
demos:
  - {id: a, query: [1], trajectory: input.csv}
orientations:
  - {name: tool, dofs: [qw, qx, qy, qz]}
