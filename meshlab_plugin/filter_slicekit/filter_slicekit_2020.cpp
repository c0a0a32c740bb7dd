// The MeshFilterInterface adapter (MeshLab 2020.09): names, classes, errors
// as `errorMessage` + false; the work is in slicekit_core.cpp and
// slicekit_plugin_glue.h.
#include "filter_slicekit_2020.h"

#include "slicekit_plugin_glue.h"

using slicekit_ml::FilterId;

FilterSliceKitPlugin::FilterSliceKitPlugin() {
  for (int i = 0; i < slicekit_ml::kFilterCount; i++) typeList << i;
  for (FilterIDType t : types()) actionList << new QAction(filterName(t), this);
}

QString FilterSliceKitPlugin::pluginName() const { return "FilterSliceKit"; }
QString FilterSliceKitPlugin::filterName(FilterIDType f) const { return slicekit_ml::info(FilterId(f)).name; }
QString FilterSliceKitPlugin::filterInfo(FilterIDType f) const { return slicekit_ml::info(FilterId(f)).info; }

MeshFilterInterface::FilterClass FilterSliceKitPlugin::getClass(QAction* a) {
  return slicekit_ml::filter_class<MeshFilterInterface>(FilterId(ID(a)));
}

MeshFilterInterface::FILTER_ARITY FilterSliceKitPlugin::filterArity(QAction*) const { return SINGLE_MESH; }
int FilterSliceKitPlugin::getPreConditions(QAction*) const { return MeshModel::MM_FACEVERT; }
int FilterSliceKitPlugin::getRequirements(QAction* a) { return slicekit_ml::data_mask(FilterId(ID(a))); }

int FilterSliceKitPlugin::postCondition(QAction* a) const {
  return slicekit_ml::post_condition(FilterId(ID(a)));
}

void FilterSliceKitPlugin::initParameterSet(QAction* a, MeshModel& m, RichParameterList& par) {
  slicekit_ml::add_parameters(FilterId(ID(a)), m.cm, par);
}

bool FilterSliceKitPlugin::applyFilter(QAction* a, MeshDocument& md, const RichParameterList& par,
                                       vcg::CallBackPos* cb) {
  const FilterId id = FilterId(ID(a));
  try {
    slicekit_ml::Results r = slicekit_ml::apply(id, md, par, cb);
    Log("%s: %s", slicekit_ml::info(id).name, slicekit_ml::format(r).c_str());
    return true;
  } catch (const std::exception& e) {  // slicekit::Error, std::runtime_error, std::bad_alloc
    const std::string msg = slicekit_ml::error_message(e);
    errorMessage = QString::fromStdString(msg);
    Log("%s failed: %s", slicekit_ml::info(id).name, msg.c_str());
    return false;
  }
}

MESHLAB_PLUGIN_NAME_EXPORTER(FilterSliceKitPlugin)
