# python launch/evaluate.py env=social_nav suite=social_nav tournament=social_nav: every entrant on the same
# cases of every scenario (with suite=; without it, on the env's random rooms)
# entrants: the classical planners (tasks/social_nav/planners.py), random, or a run / pretrained folder
policies: [orca, social_force, dwa, stand_still, pretrained/social_nav_ppo, pretrained/social_nav_ppo_cl, pretrained/social_nav_ppo_cl_stop]
episodes: 500
reference: null
