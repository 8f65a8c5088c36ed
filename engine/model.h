// A model's source file, compiled once per SIMD target: include this header first, write the model
// between FORCELAB_MODEL_BEGIN(name) and FORCELAB_MODEL_END(name, Class) (a plug-in: FORCELAB_PLUGIN_MODEL),
// and the engine does the rest (README "Writing a model"):
//
//   #include "engine/model.h"
//   FORCELAB_MODEL_BEGIN(my_model)
//   struct Kernel { ... };                    // a pair kernel (engine/pair_kernel.h)
//   class MyModel final : public forcelab::ForceModel {
//    public:
//     static constexpr std::string_view kName = "my_model", kDescription = "what it is";
//     static std::vector<forcelab::ParamSpec> parameters();
//     static forcelab::ModelTesting testing();
//     explicit MyModel(const forcelab::ParamValues& values);
//     ...                                     // compute() calls engine::acceleration_pass(...) and so on
//   };
//   FORCELAB_PLUGIN_MODEL(my_model, MyModel)  // or, in forcelab's tree, FORCELAB_MODEL_END
//
// Between the two macros the code is inside forcelab::<target>::<name>: forcelab's names, the engine's
// passes (engine::block_pass, ...) and the kernels' vector operations (Sqrt, Exp, MulAdd, ...) need no
// qualification. The whole block is compiled once for each SIMD target that this build has (Highway's
// foreach_target.h re-includes the file, __BASE_FILE__, once per target), so its kernels are inlined into
// that target's passes. A model object is made for the target chosen when it is made (choose_simd_target)
// and runs on it for its life; its registry entry (forcelab::<name>_entry(), added by FORCELAB_PLUGIN_MODEL)
// makes it so. Code before FORCELAB_MODEL_BEGIN is read once per target too: #include lines only.

// The first time: compile the including file once per further target, from its top.
#ifndef FORCELAB_ENGINE_MODEL_H_STARTED
#define FORCELAB_ENGINE_MODEL_H_STARTED
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE __BASE_FILE__
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#endif

#include "engine/pair_loop-inl.h"

// Per target: the parts of FORCELAB_MODEL_END that exist once, expanded only in the last pass over the
// file (Highway's HWY_ONCE).
#undef FORCELAB_MODEL_ONCE_
#if HWY_ONCE
#define FORCELAB_MODEL_ONCE_(...) __VA_ARGS__
#else
#define FORCELAB_MODEL_ONCE_(...)
#endif

#ifndef FORCELAB_ENGINE_MODEL_H_
#define FORCELAB_ENGINE_MODEL_H_
#include <memory>
#include <string>

#include "core/plugin.h"
#include "core/registry.h"

#define FORCELAB_MODEL_BEGIN(name)    \
  HWY_BEFORE_NAMESPACE();             \
  namespace forcelab::HWY_NAMESPACE { \
  namespace name {

// Closes the model's block and defines, once, forcelab::<name>_entry(): the model's registry entry, whose
// factory makes the model of the SIMD target chosen at that moment.
#define FORCELAB_MODEL_END(name, Class)                                                               \
  }                                                                                                   \
  inline std::unique_ptr<::forcelab::ForceModel> make_##name(const ::forcelab::ParamValues& values) { \
    return std::make_unique<name::Class>(values);                                                     \
  }                                                                                                   \
  }                                                                                                   \
  HWY_AFTER_NAMESPACE();                                                                              \
  FORCELAB_MODEL_ONCE_(namespace forcelab {                                                           \
    HWY_EXPORT(make_##name);                                                                          \
    ModelEntry name##_entry() {                                                                       \
      using M = HWY_NAMESPACE::name::Class;                                                           \
      return {{std::string(M::kName), std::string(M::kDescription), M::parameters(),                  \
               [](const ParamValues& values) { return HWY_DYNAMIC_DISPATCH(make_##name)(values); }},  \
              M::testing()};                                                                          \
    }                                                                                                 \
  })

// FORCELAB_MODEL_END, and the plug-in's entry point (core/plugin.h) registering the model.
#define FORCELAB_PLUGIN_MODEL(name, Class) \
  FORCELAB_MODEL_END(name, Class)          \
  FORCELAB_MODEL_ONCE_(FORCELAB_PLUGIN(registry) { registry.add(::forcelab::name##_entry()); })

#endif  // FORCELAB_ENGINE_MODEL_H_
