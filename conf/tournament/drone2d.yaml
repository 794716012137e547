# python launch/evaluate.py tournament=drone2d: every entrant plays the same 20 balloon games
# entrants: random, an expert of the task (pid), or a run / pretrained folder
policies: [pid, random]
episodes: 20
reference:          # the paper's balloons per 100-s game
  human: 51
  pid: 55
  sac: 66
