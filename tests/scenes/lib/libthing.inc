// found through a library path (-L tests/scenes/lib); included as "libthing"
#declare Lib_Finish = finish { diffuse 0.9 emission 0.05 }
