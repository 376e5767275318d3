// included inside global_settings { } by scene.pov
radiosity { count 20 recursion_limit 1 error_bound 1.5 }
