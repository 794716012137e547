backends: []
