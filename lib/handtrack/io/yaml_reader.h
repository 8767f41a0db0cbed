#pragma once

#include <yaml-cpp/yaml.h>

#include <set>
#include <string>

#include "handtrack/util/error.h"

namespace handtrack {

// Strict access to a YAML mapping: every read names the file and the field
// on failure, and Finish() rejects keys nobody read (typos).
class YamlMap {
 public:
  YamlMap(const YAML::Node& node, std::string file, std::string prefix)
      : node_(node), file_(std::move(file)), prefix_(std::move(prefix)) {
    if (!node_.IsMap()) HT_THROW(file_, ": ", Where(), " must be a mapping");
  }

  bool Has(const std::string& key) const { return bool(node_[key]); }

  template <typename T>
  T Get(const std::string& key) {
    read_.insert(key);
    const YAML::Node value = node_[key];
    if (!value) HT_THROW(file_, ": missing field '", Field(key), "'");
    try {
      return value.as<T>();
    } catch (const YAML::Exception&) {
      HT_THROW(file_, ": field '", Field(key), "' has the wrong type");
    }
  }

  template <typename T>
  T Get(const std::string& key, const T& fallback) {
    return Has(key) ? Get<T>(key) : (read_.insert(key), fallback);
  }

  YamlMap Sub(const std::string& key) {
    read_.insert(key);
    return YamlMap(node_[key], file_, Field(key));
  }

  YAML::Node Raw(const std::string& key) {
    read_.insert(key);
    return node_[key];
  }

  void Finish() const {
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (!read_.count(key))
        HT_THROW(file_, ": unknown field '", Field(key), "'");
    }
  }

  std::string Field(const std::string& key) const {
    return prefix_.empty() ? key : prefix_ + "." + key;
  }
  const std::string& file() const { return file_; }

 private:
  std::string Where() const {
    return prefix_.empty() ? "the document" : prefix_;
  }
  YAML::Node node_;
  std::string file_;
  std::string prefix_;
  std::set<std::string> read_;
};

// Loads a YAML file and checks `format` and `version`.
YAML::Node LoadYamlDocument(const std::string& path, const std::string& format,
                            int max_version);

}  // namespace handtrack
