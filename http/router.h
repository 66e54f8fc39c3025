// The API's routes: paths as the OpenAPI document writes them
// ("/v1/devices/{serial}/runs/{run_id}"), matched against a request's path. A
// path with no route for the method gets the methods it has (for 405's Allow).
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace imucal {

// The path's parameters, percent-decoded, by their names in the template.
class PathParams {
 public:
  // The value of `name`, "" when the route has no such parameter.
  const std::string& operator[](std::string_view name) const;
  void Add(std::string_view name, std::string value) { values_.emplace_back(name, std::move(value)); }

 private:
  std::vector<std::pair<std::string_view, std::string>> values_;
};

class Router {
 public:
  // Adds a route for `method` ("GET" routes answer HEAD too); `id` comes back
  // from Find. Templates are literal segments and {name} segments.
  void Add(std::string_view method, std::string_view path_template, int id);

  struct Match {
    int id = -1;       // the route, or -1
    PathParams params;
    // With no route for the method: the methods the path has, "GET, HEAD, POST",
    // or "" when no route has the path.
    std::string allow;
    // The template the path matched, for any method ("" when none did).
    std::string_view path_template;
  };
  // `raw_path` as the request sent it (percent-encoded); each segment is decoded
  // after the path is split, so "%2F" never makes a new one.
  Match Find(std::string_view method, std::string_view raw_path) const;

 private:
  struct Route {
    std::string method;
    std::string path_template;
    std::vector<std::string> segments;  // "{name}" for a parameter
    int id;
  };
  std::vector<Route> routes_;
};

}  // namespace imucal
