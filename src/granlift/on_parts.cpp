#include "granlift/on_parts.hpp"

#include <omp.h>

#include <exception>
#include <span>
#include <stdexcept>
#include <string>

#include "granlift/io/errors.hpp"

namespace granlift {

int max_over_parts(const Domain *d, int v) {
  if (d == nullptr) return v;
  double x = v;
  d->max_over_parts(std::span(&x, 1));
  return int(x);
}

std::string layout_text(const Domain *d) {
  const std::string threads = std::to_string(omp_get_max_threads()) + " threads";
  return d ? std::to_string(d->parts()) + " ranks x " + threads : threads;
}

namespace {
// An error's kind as the first character of its shared text, and back.
std::string tagged(char kind, const char *what) { return std::string(1, kind) + what; }

[[noreturn]] void rethrow_tagged(const std::string &text) {
  const std::string what = text.substr(1);
  switch (text[0]) {
  case 'I': throw InputError(what);
  case 'O': throw OutputError(what);
  case 'A': throw std::invalid_argument(what);
  default: throw std::runtime_error(what);
  }
}
} // namespace

void lead_writes(const Domain *d, const std::function<void()> &write) {
  if (d == nullptr) return write();
  std::string error;
  if (d->part() == 0) {
    try {
      write();
    } catch (const InputError &e) {
      error = tagged('I', e.what());
    } catch (const OutputError &e) {
      error = tagged('O', e.what());
    } catch (const std::invalid_argument &e) {
      error = tagged('A', e.what());
    } catch (const std::exception &e) {
      error = tagged('R', e.what());
    }
  }
  error = d->first_text(error);
  if (!error.empty()) rethrow_tagged(error);
}

} // namespace granlift
