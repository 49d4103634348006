format: tsm-dataset
version: 1
demos:
  - {id: a, trajectory: input.csv}
