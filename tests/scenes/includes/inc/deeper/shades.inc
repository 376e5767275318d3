// the innermost include: a finish and the radiosity settings
#declare Shade_Finish = finish { diffuse 0.7 }
global_settings { radiosity { count 20 recursion_limit 1 } }
