# python launch/evaluate.py env=social_nav env.goal_observation=path suite=social_nav tournament=social_nav_path:
# the entrants that steer by the path around the static map (the observed goal bearing is the path's), on
# the same cases as tournament=social_nav's; stand_still reads no observation, so its numbers prove the cases
# are the stored table's (python -m benchmarks.social_nav_suite_add <the .json>)
policies: [stand_still, orca, dwa, pretrained/social_nav_yield]
episodes: 500
reference: null
