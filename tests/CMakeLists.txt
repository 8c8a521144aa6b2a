# Integration tests: the shipped scene files through the conversion layer and the engine.
pto_add_test(NAME pto_scenes_test LABEL integration TIMEOUT 600
  SOURCES shipped_scenes_test.cc
  LIBS pto::server)
