// SliceKit filters for MeshLab 2020.09 (Debian 12's meshlab, the
// MeshFilterInterface API, float). A thin adapter over slicekit_core.h.
#ifndef FILTER_SLICEKIT_2020_H
#define FILTER_SLICEKIT_2020_H

#include <common/interfaces.h>

class FilterSliceKitPlugin : public QObject, public MeshFilterInterface {
  Q_OBJECT
  MESHLAB_PLUGIN_IID_EXPORTER(MESH_FILTER_INTERFACE_IID)
  Q_INTERFACES(MeshFilterInterface)

 public:
  FilterSliceKitPlugin();

  QString pluginName() const override;
  QString filterName(FilterIDType filter) const override;
  QString filterInfo(FilterIDType filter) const override;
  FilterClass getClass(QAction* a) override;
  FILTER_ARITY filterArity(QAction*) const override;
  int getPreConditions(QAction*) const override;
  int getRequirements(QAction*) override;
  int postCondition(QAction*) const override;
  void initParameterSet(QAction*, MeshModel& m, RichParameterList& par) override;
  bool applyFilter(QAction* action, MeshDocument& md, const RichParameterList& par, vcg::CallBackPos* cb) override;
};

#endif
