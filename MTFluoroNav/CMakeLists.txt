# Scripted module MTFluoroNav: the clinician's workflow panel (Slicer mode only). Its
# Slicer-free part, MTFluoroNavLib, is tested without Slicer by Testing/Python/TestModuleLogic.py.
set(MODULE_NAME MTFluoroNav)
set(MODULE_PYTHON_SCRIPTS
  ${MODULE_NAME}.py
  MTFluoroNavLib/__init__.py
  MTFluoroNavLib/calibration.py
  MTFluoroNavLib/devices.py
  MTFluoroNavLib/flags.py
  MTFluoroNavLib/frames.py
  MTFluoroNavLib/navigation.py
  MTFluoroNavLib/workflow.py
  )
set(MODULE_PYTHON_RESOURCES
  Resources/UI/${MODULE_NAME}.ui
  )
slicerMacroBuildScriptedModule(
  NAME ${MODULE_NAME}
  SCRIPTS ${MODULE_PYTHON_SCRIPTS}
  RESOURCES ${MODULE_PYTHON_RESOURCES}
  WITH_GENERIC_TESTS
  )
# The frame and pyramid definitions the panel starts from, beside the module's other resources.
foreach(f Frames/MountingFrame19.frame.json Phantoms/Pyramid13.pyramid.json)
  get_filename_component(d ${f} DIRECTORY)
  file(COPY ${PROJECT_SOURCE_DIR}/Resources/${f}
       DESTINATION ${CMAKE_BINARY_DIR}/${Slicer_QTSCRIPTEDMODULES_LIB_DIR}/Resources/${d})
  install(FILES ${PROJECT_SOURCE_DIR}/Resources/${f}
          DESTINATION ${Slicer_INSTALL_QTSCRIPTEDMODULES_LIB_DIR}/Resources/${d} COMPONENT Runtime)
endforeach()
# Tesseract's English model from the superbuild (External_tessdata.cmake): the panel points
# TESSDATA_PREFIX at Resources/tessdata for the monitor's OCR.
if(MTFN_TESSDATA_DIR AND EXISTS ${MTFN_TESSDATA_DIR}/eng.traineddata)
  file(COPY ${MTFN_TESSDATA_DIR}/eng.traineddata
       DESTINATION ${CMAKE_BINARY_DIR}/${Slicer_QTSCRIPTEDMODULES_LIB_DIR}/Resources/tessdata)
  install(FILES ${MTFN_TESSDATA_DIR}/eng.traineddata
          DESTINATION ${Slicer_INSTALL_QTSCRIPTEDMODULES_LIB_DIR}/Resources/tessdata COMPONENT Runtime)
endif()
