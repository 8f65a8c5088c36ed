#pragma once
// Registry: the one table of names. Each model and integrator has a name, a one-line description, a
// parameter table and a factory; the CLI's `list`, scene validation and the tests all read it.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/force_model.h"
#include "core/integrator.h"
#include "core/model_testing.h"
#include "core/parameters.h"

namespace forcelab {

template <class Product>
struct RegistryEntry {
  std::string name;
  std::string description;
  std::vector<ParamSpec> parameters;
  std::function<std::unique_ptr<Product>(const ParamValues&)> make;
};

// A model's entry also says how the tools test it (core/model_testing.h).
struct ModelEntry : RegistryEntry<ForceModel> {
  ModelTesting testing;
};

// The entry of a model class with a kName, a static parameters() and a constructor from ParamValues.
template <class Model>
ModelEntry model_entry(std::string description, ModelTesting testing) {
  return {{std::string(Model::kName), std::move(description), Model::parameters(),
           [](const ParamValues& v) { return std::make_unique<Model>(v); }},
          std::move(testing)};
}
using IntegratorEntry = RegistryEntry<Integrator>;

class Registry {
 public:
  // Throws InputError if the name is taken.
  void add(ModelEntry entry) { add_to(models_, "model", std::move(entry)); }
  void add(IntegratorEntry entry) { add_to(integrators_, "integrator", std::move(entry)); }

  const std::vector<ModelEntry>& models() const { return models_; }
  const std::vector<IntegratorEntry>& integrators() const { return integrators_; }
  const ModelEntry* find_model(std::string_view name) const { return find(models_, name); }
  const IntegratorEntry* find_integrator(std::string_view name) const { return find(integrators_, name); }

 private:
  template <class Entry>
  static void add_to(std::vector<Entry>& entries, const char* kind, Entry entry) {
    if (find(entries, entry.name))
      throw InputError(std::string(kind) + " '" + entry.name + "' is already registered");
    entries.push_back(std::move(entry));
  }
  template <class Entry>
  static const Entry* find(const std::vector<Entry>& entries, std::string_view name) {
    for (const auto& e : entries)
      if (e.name == name) return &e;
    return nullptr;
  }
  std::vector<ModelEntry> models_;
  std::vector<IntegratorEntry> integrators_;
};

// The registry of everything forcelab ships: models/builtin.cpp and integrators/builtin.cpp add to it.
void add_builtin_models(Registry& registry);
void add_builtin_integrators(Registry& registry);
inline Registry builtin_registry() {
  Registry r;
  add_builtin_models(r);
  add_builtin_integrators(r);
  return r;
}

}  // namespace forcelab
