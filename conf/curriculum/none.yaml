# no curriculum: the env parameters stay as configured
name: none
