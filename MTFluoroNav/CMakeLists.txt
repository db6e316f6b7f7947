# Scripted module MTFluoroNav: the clinician's workflow panel (Slicer mode only).
set(MODULE_NAME MTFluoroNav)
set(MODULE_PYTHON_SCRIPTS ${MODULE_NAME}.py)
set(MODULE_PYTHON_RESOURCES)
slicerMacroBuildScriptedModule(
  NAME ${MODULE_NAME}
  SCRIPTS ${MODULE_PYTHON_SCRIPTS}
  RESOURCES ${MODULE_PYTHON_RESOURCES}
  WITH_GENERIC_TESTS
  )
