// SliceKit filters for MeshLab 2022+ (FilterPlugin API; built and tested for
// 2025.07, the MeshLab inside pymeshlab 2025.7). A thin adapter over
// slicekit_core.h.
#ifndef FILTER_SLICEKIT_2025_H
#define FILTER_SLICEKIT_2025_H

#include <common/plugins/interfaces/filter_plugin.h>

class FilterSliceKitPlugin : public QObject, public FilterPlugin {
  Q_OBJECT
  MESHLAB_PLUGIN_IID_EXPORTER(FILTER_PLUGIN_IID)
  Q_INTERFACES(FilterPlugin)

 public:
  FilterSliceKitPlugin();

  QString pluginName() const override;
  QString vendor() const override;
  QString filterName(ActionIDType filter) const override;
  QString pythonFilterName(ActionIDType filter) const override;
  QString filterInfo(ActionIDType filter) const override;
  FilterClass getClass(const QAction* a) const override;
  FilterArity filterArity(const QAction*) const override;
  int getPreConditions(const QAction*) const override;
  int getRequirements(const QAction*) override;
  int postCondition(const QAction*) const override;
  RichParameterList initParameterList(const QAction*, const MeshModel& m) override;
  std::map<std::string, QVariant> applyFilter(const QAction* action, const RichParameterList& par, MeshDocument& md,
                                              unsigned int& postConditionMask, vcg::CallBackPos* cb) override;
};

#endif
