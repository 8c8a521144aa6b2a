# Integration tests: the shipped scene files through the conversion layer and the engine.
set(PTO_SCENES_RENDERED_TESTS "")
if(PTO_WITH_OSMESA)
  set(PTO_SCENES_RENDERED_TESTS observation_models_agreement_test.cc)
endif()
pto_add_test(NAME pto_scenes_test LABEL integration TIMEOUT 600
  SOURCES shipped_scenes_test.cc ${PTO_SCENES_RENDERED_TESTS}
  LIBS pto::server)
