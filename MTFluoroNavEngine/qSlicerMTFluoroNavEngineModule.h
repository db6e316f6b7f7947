#ifndef __qSlicerMTFluoroNavEngineModule_h
#define __qSlicerMTFluoroNavEngineModule_h
// The hidden loadable module MTFluoroNavEngine: no panel; it exists for its logic
// (vtkSlicerMTFluoroNavEngineLogic) and for the vtkMTFN classes its library carries.
#include "qSlicerLoadableModule.h"

#include "qSlicerMTFluoroNavEngineModuleExport.h"

class Q_SLICER_QTMODULES_MTFLUORONAVENGINE_EXPORT qSlicerMTFluoroNavEngineModule : public qSlicerLoadableModule {
  Q_OBJECT
  Q_PLUGIN_METADATA(IID "org.slicer.modules.loadable.qSlicerLoadableModule/1.0");
  Q_INTERFACES(qSlicerLoadableModule);

public:
  typedef qSlicerLoadableModule Superclass;
  explicit qSlicerMTFluoroNavEngineModule(QObject* parent = nullptr);
  ~qSlicerMTFluoroNavEngineModule() override;

  qSlicerGetTitleMacro(QTMODULE_TITLE);

  QString helpText() const override;
  QString acknowledgementText() const override;
  QStringList contributors() const override;
  QStringList categories() const override;
  bool isHidden() const override;

protected:
  qSlicerAbstractModuleRepresentation* createWidgetRepresentation() override;
  vtkMRMLAbstractLogic* createLogic() override;

private:
  Q_DISABLE_COPY(qSlicerMTFluoroNavEngineModule);
};

#endif
