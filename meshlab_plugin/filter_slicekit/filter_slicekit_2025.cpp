// The FilterPlugin adapter (MeshLab 2022+ / 2025.07): names, classes and the
// result map; the work is in slicekit_core.cpp and slicekit_plugin_glue.h.
#include "filter_slicekit_2025.h"

#include <common/mlexception.h>

#include "slicekit_plugin_glue.h"

using slicekit_ml::FilterId;

FilterSliceKitPlugin::FilterSliceKitPlugin() {
  for (int i = 0; i < slicekit_ml::kFilterCount; i++) typeList.push_back(i);
  for (ActionIDType t : types()) actionList.push_back(new QAction(filterName(t), this));
}

QString FilterSliceKitPlugin::pluginName() const { return "FilterSliceKit"; }
QString FilterSliceKitPlugin::vendor() const { return "SliceKit"; }

QString FilterSliceKitPlugin::filterName(ActionIDType f) const { return slicekit_ml::info(FilterId(f)).name; }
QString FilterSliceKitPlugin::pythonFilterName(ActionIDType f) const {
  return slicekit_ml::info(FilterId(f)).python_name;
}
QString FilterSliceKitPlugin::filterInfo(ActionIDType f) const { return slicekit_ml::info(FilterId(f)).info; }

FilterPlugin::FilterClass FilterSliceKitPlugin::getClass(const QAction* a) const {
  return slicekit_ml::filter_class<FilterPlugin>(FilterId(ID(a)));
}

FilterPlugin::FilterArity FilterSliceKitPlugin::filterArity(const QAction*) const { return SINGLE_MESH; }
int FilterSliceKitPlugin::getPreConditions(const QAction*) const { return MeshModel::MM_FACEVERT; }
int FilterSliceKitPlugin::getRequirements(const QAction* a) { return slicekit_ml::data_mask(FilterId(ID(a))); }

int FilterSliceKitPlugin::postCondition(const QAction* a) const {
  return slicekit_ml::post_condition(FilterId(ID(a)));
}

RichParameterList FilterSliceKitPlugin::initParameterList(const QAction* a, const MeshModel& m) {
  RichParameterList par;
  slicekit_ml::add_parameters(FilterId(ID(a)), m.cm, par);
  return par;
}

std::map<std::string, QVariant> FilterSliceKitPlugin::applyFilter(const QAction* a, const RichParameterList& par,
                                                                  MeshDocument& md, unsigned int&,
                                                                  vcg::CallBackPos* cb) {
  const FilterId id = FilterId(ID(a));
  slicekit_ml::Results r;
  try {
    r = slicekit_ml::apply(id, md, par, cb);
  } catch (const std::exception& e) {  // slicekit::Error, std::runtime_error, std::bad_alloc
    throw MLException(QString::fromStdString(slicekit_ml::error_message(e)));
  }
  log("%s: %s", slicekit_ml::info(id).name, slicekit_ml::format(r).c_str());
  std::map<std::string, QVariant> out;
  for (const auto& kv : r) out[kv.first] = QVariant(kv.second);
  return out;
}

MESHLAB_PLUGIN_NAME_EXPORTER(FilterSliceKitPlugin)
