# metrics.csv is always written; these are extra backends
backends: [csv, rerun]
