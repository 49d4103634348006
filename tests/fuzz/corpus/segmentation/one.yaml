format: tsm-segmentation
version: 1
demos:
  - {id: run1, boundaries: [], labels: [0]}
