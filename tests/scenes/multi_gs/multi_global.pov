// Several global_settings blocks; radiosity in the second; an object's own radiosity block.
#version 3.7;
global_settings { assumed_gamma 1 max_trace_level 8 }
global_settings {
  radiosity {
    pretrace_start 0.08 pretrace_end 0.04
    count 20 recursion_limit 1
  }
}
global_settings { ambient_light 1 }
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
light_source { <2, 4, -3> color rgb 1 }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb 0.7 } radiosity { importance 0.5 } }
plane { y, 0 pigment { rgb 0.6 } }
