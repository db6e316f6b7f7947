#include "qSlicerMTFluoroNavEngineModule.h"

#include "vtkSlicerMTFluoroNavEngineLogic.h"

qSlicerMTFluoroNavEngineModule::qSlicerMTFluoroNavEngineModule(QObject* parent) : Superclass(parent) {}

qSlicerMTFluoroNavEngineModule::~qSlicerMTFluoroNavEngineModule() = default;

QString qSlicerMTFluoroNavEngineModule::helpText() const {
  return "The MTFluoroNav engine inside Slicer: the MRML nodes of calibration, registration and "
         "navigation, and the vtkMTFN classes (slicer.vtkMTFN...) used by the MTFluoroNav module. "
         "Research software, not a medical device.";
}

QString qSlicerMTFluoroNavEngineModule::acknowledgementText() const {
  return "Method after Xing et al. (Robarts Research Institute / NDI).";
}

QStringList qSlicerMTFluoroNavEngineModule::contributors() const { return QStringList() << "MTFluoroNav team"; }

QStringList qSlicerMTFluoroNavEngineModule::categories() const { return QStringList() << "IGT"; }

bool qSlicerMTFluoroNavEngineModule::isHidden() const { return true; }

qSlicerAbstractModuleRepresentation* qSlicerMTFluoroNavEngineModule::createWidgetRepresentation() {
  return nullptr; // hidden: no panel
}

vtkMRMLAbstractLogic* qSlicerMTFluoroNavEngineModule::createLogic() { return vtkSlicerMTFluoroNavEngineLogic::New(); }
