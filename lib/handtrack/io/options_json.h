#pragma once

#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <type_traits>

#include "handtrack/util/error.h"

namespace handtrack {

// The one options serializer. Every options struct lists its fields once,
// next to its declaration:
//
//   template <typename Self, typename Visitor>
//   static void Fields(Self& self, Visitor& v) {
//     v("particles", self.particles);           // bool, integer, float,
//     v("pso", self.pso);                        // string or nested options
//     v("kind", self.kind, KindName, ParseKind);  // enum: to / from names
//   }
//
// and ToJson / FromJson turn any such struct into JSON and back. Run configs
// (config.json beside results, <out>.config.json of handtrack-track), model
// configs and --config files all go through these.
using OptionsJson = nlohmann::ordered_json;

namespace options_json_internal {
struct Probe {
  template <typename... A>
  void operator()(const char*, A&&...) {}
};
}  // namespace options_json_internal

template <typename T>
concept HasFields = requires(T& t, options_json_internal::Probe& p) {
  T::Fields(t, p);
};

template <HasFields T>
OptionsJson ToJson(const T& options);

// Sets the fields `j` names; the others keep their values, so a config may
// name only what differs from the defaults. Throws naming `source` and the
// field's path (e.g. "fitter.pso.particles") on an unknown field, a value of
// the wrong type or an integer out of range. Does not call Validate().
template <HasFields T>
void FromJson(const OptionsJson& j, T* options, const std::string& source,
              const std::string& path = "");

// Parses a JSON file; throws naming the file when it cannot be read or is
// not valid JSON.
OptionsJson ReadJsonFile(const std::filesystem::path& path);

// The double nearest the shortest decimal that round-trips `value` (so
// 0.1f is written as 0.1, not 0.10000000149011612).
double ShortestDouble(float value);

namespace options_json_internal {

template <typename>
inline constexpr bool kAlwaysFalse = false;

class Writer {
 public:
  template <typename T>
  void operator()(const char* name, const T& value) {
    if constexpr (HasFields<T>) {
      out[name] = ToJson(value);
    } else if constexpr (std::is_same_v<T, float>) {
      out[name] = ShortestDouble(value);
    } else {
      out[name] = value;
    }
  }
  template <typename T, typename ToName, typename FromName>
  void operator()(const char* name, const T& value, ToName to_name, FromName) {
    out[name] = to_name(value);
  }

  OptionsJson out = OptionsJson::object();
};

class Reader {
 public:
  Reader(const OptionsJson& j, const std::string& source,
         const std::string& path)
      : j_(j), source_(source), path_(path) {
    if (!j_.is_object()) {
      HT_THROW(source_, ": ", path_.empty() ? "the options" : path_,
               " must be a JSON object, got ", j_.dump());
    }
  }

  template <typename T>
  void operator()(const char* name, T& value) {
    const OptionsJson* v = Find(name);
    if (v == nullptr) return;
    const std::string where = Where(name);
    if constexpr (HasFields<T>) {
      FromJson(*v, &value, source_, where);
    } else if constexpr (std::is_same_v<T, bool>) {
      if (!v->is_boolean()) Fail(where, "true or false", *v);
      value = v->get<bool>();
    } else if constexpr (std::is_integral_v<T>) {
      if (!v->is_number_integer()) Fail(where, "an integer", *v);
      using Limits = std::numeric_limits<T>;
      const bool fits = v->is_number_unsigned()
                            ? v->get<unsigned long long>() <=
                                  static_cast<unsigned long long>(Limits::max())
                            : std::is_signed_v<T> &&
                                  v->get<long long>() >=
                                      static_cast<long long>(Limits::min()) &&
                                  v->get<long long>() <=
                                      static_cast<long long>(Limits::max());
      if (!fits) {
        Fail(where,
             StrCat("an integer in [", +Limits::min(), ", ", +Limits::max(),
                    "]"),
             *v);
      }
      value = v->is_number_unsigned() ? T(v->get<unsigned long long>())
                                      : T(v->get<long long>());
    } else if constexpr (std::is_floating_point_v<T>) {
      if (!v->is_number()) Fail(where, "a number", *v);
      value = T(v->get<double>());
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (!v->is_string()) Fail(where, "a string", *v);
      value = v->get<std::string>();
    } else {
      static_assert(kAlwaysFalse<T>, "no JSON conversion for this field");
    }
  }

  template <typename T, typename ToName, typename FromName>
  void operator()(const char* name, T& value, ToName, FromName from_name) {
    const OptionsJson* v = Find(name);
    if (v == nullptr) return;
    const std::string where = Where(name);
    if (!v->is_string()) Fail(where, "a name", *v);
    try {
      value = from_name(v->get<std::string>());
    } catch (const Error& e) {
      HT_THROW(source_, ": ", where, ": ", e.what());
    }
  }

  // Throws on a field no Fields() call named.
  void Finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (!seen_.count(it.key())) {
        HT_THROW(source_, ": unknown option '", Where(it.key()), "'");
      }
    }
  }

 private:
  const OptionsJson* Find(const char* name) {
    seen_.insert(name);
    const auto it = j_.find(name);
    return it == j_.end() ? nullptr : &*it;
  }
  std::string Where(const std::string& name) const {
    return path_.empty() ? name : path_ + "." + name;
  }
  [[noreturn]] void Fail(const std::string& where, const std::string& expected,
                         const OptionsJson& got) const {
    HT_THROW(source_, ": ", where, ": expected ", expected, ", got ",
             got.dump());
  }

  const OptionsJson& j_;
  const std::string& source_;
  std::string path_;
  std::set<std::string> seen_;
};

}  // namespace options_json_internal

template <HasFields T>
OptionsJson ToJson(const T& options) {
  options_json_internal::Writer w;
  T::Fields(options, w);
  return w.out;
}

template <HasFields T>
void FromJson(const OptionsJson& j, T* options, const std::string& source,
              const std::string& path) {
  options_json_internal::Reader r(j, source, path);
  T::Fields(*options, r);
  r.Finish();
}

}  // namespace handtrack
