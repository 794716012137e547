backends: [rerun]
