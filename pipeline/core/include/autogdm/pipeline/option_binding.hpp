#pragma once

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <type_traits>

#include "autogdm/formats/error.hpp"
#include "autogdm/pipeline/option_set.hpp"

namespace autogdm {

// Typed options, PDAL-style (`args.add("cell", "...", m_cell, 0.1)`): a stage lists its options
// once, each bound to a member of its own settings struct, in a function that both declares them
// and reads them back, so no option name is spelt twice and the stage's code uses typed members:
//
//   struct StlSettings { std::string dir; double cell = 0; };
//   void bind(OptionBinding<StlSettings>& b) {
//     b.add({"cell", "cell size in metres", 0.0}, &StlSettings::cell, Bounds::at_least(0));
//   }
//   declare:  OptionBinding<StlSettings>::declare(options, bind);
//   run:      StlSettings s = OptionBinding<StlSettings>::read(options, bind);
//
// Integer members may be int or uint64_t (stored as long long), paths std::filesystem::path
// (stored as a string); every other member has an option type.
template <class Settings>
class OptionBinding {
 public:
  using Bind = void (*)(OptionBinding&);

  static void declare(OptionSet& options, Bind bind) {
    OptionBinding b(&options, nullptr, nullptr);
    bind(b);
  }
  static Settings read(const OptionSet& options, Bind bind) {
    Settings s{};
    OptionBinding b(nullptr, &options, &s);
    bind(b);
    return s;
  }

  // The spec's default value gives the option's type; the target takes the value. A target is
  // a member (`&Settings::cell`) or, for a member of a member, a function returning a reference
  // (`[](Settings& s) -> double& { return s.sensor.rise_s; }`).
  template <class Target>
  void add(OptionSpec spec, Target target, Bounds bounds = {}) {
    if (declaring_) {
      declaring_->declare(std::move(spec), bounds);
      return;
    }
    assign(at(target), spec.name);
  }

  // A word from a fixed list (the first is the default); a string target takes the word, a bool
  // target is true when the word is `true_word`. Another word fails naming the option and list.
  template <class Target>
  void add_choice(OptionSpec spec, Target target, std::initializer_list<const char*> words,
                  const char* true_word = nullptr) {
    if (declaring_) {
      declaring_->declare(std::move(spec));
      return;
    }
    const std::string& word = reading_->get<std::string>(spec.name);
    std::string list;
    for (const char* w : words) {
      if (word == w) {
        using Member = std::remove_reference_t<decltype(at(target))>;
        if constexpr (std::is_same_v<Member, bool>) {
          at(target) = true_word && word == true_word;
        } else {
          at(target) = word;
        }
        return;
      }
      list += (list.empty() ? "" : ", ") + std::string(w);
    }
    throw Error(option_flag(spec.name) + " must be one of " + list + ", not '" + word + "'");
  }

 private:
  template <class Target>
  auto& at(Target target) {
    if constexpr (std::is_member_object_pointer_v<Target>) {
      return settings_->*target;
    } else {
      return target(*settings_);
    }
  }
  template <class Member>
  void assign(Member& member, const std::string& name) {
    if constexpr (std::is_same_v<Member, int>) {
      member = int(reading_->get<long long>(name));
    } else if constexpr (std::is_same_v<Member, uint64_t>) {
      member = uint64_t(reading_->get<long long>(name));
    } else if constexpr (std::is_same_v<Member, std::filesystem::path>) {
      member = reading_->get<std::string>(name);
    } else {
      member = reading_->get<Member>(name);
    }
  }

  OptionBinding(OptionSet* declaring, const OptionSet* reading, Settings* settings)
      : declaring_(declaring), reading_(reading), settings_(settings) {}
  OptionSet* declaring_;
  const OptionSet* reading_;
  Settings* settings_;
};

}  // namespace autogdm
