// Strings that contain braces, quotes, keywords and comment markers.
#version 3.7;
global_settings { assumed_gamma 1 }
#declare Title = "sky_sphere { pigment { rgb 1 } } /* not a comment */ // nor this";
#declare Quote = "a \"quoted\" } brace";
#declare Path = "C:\\scenes\\{braces}\\";
#debug concat(Title, "\n", Quote, "\n")
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
light_source { <2, 4, -3> color rgb 1 }
text { ttf "timrom.ttf" "}{ light_source {" 0.1, 0 pigment { rgb 1 } scale 0.3 translate <-1, 1, 0> }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb 0.7 } }
