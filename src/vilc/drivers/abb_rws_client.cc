#include "vilc/drivers/abb_rws_client.h"

#include <curl/curl.h>

#include <cmath>
#include <cstdlib>
#include <mutex>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace vilc {
namespace {

using Json = nlohmann::json;

// Longest part of an error answer quoted in a message.
constexpr size_t kQuotedBodyChars = 200;

size_t AppendBody(char* data, size_t size, size_t count, void* out) {
  static_cast<std::string*>(out)->append(data, size * count);
  return size * count;
}

void InitCurlOnce() {
  static std::once_flag once;
  std::call_once(once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
}

// The state objects of an answer: RWS' `_embedded._state`, RWS 2's `state`
// or `_embedded.resources`.
const Json* StateList(const Json& json) {
  if (json.contains("_embedded")) {
    const Json& embedded = json["_embedded"];
    for (const char* key : {"_state", "resources"}) {
      if (embedded.contains(key) && embedded[key].is_array()) {
        return &embedded[key];
      }
    }
  }
  if (json.contains("state") && json["state"].is_array()) {
    return &json["state"];
  }
  return nullptr;
}

std::string JsonText(const Json& value) {
  return value.is_string() ? value.get<std::string>() : value.dump();
}

int JsonInt(const Json& object, const char* key) {
  if (!object.contains(key)) {
    return 0;
  }
  return std::atoi(JsonText(object[key]).c_str());
}

RwsElogEntry ElogEntry(const Json& item) {
  RwsElogEntry entry;
  const std::string title = item.value("_title", std::string());
  const size_t slash = title.rfind('/');
  entry.sequence = std::atoi(title.substr(slash == std::string::npos ? 0 : slash + 1).c_str());
  entry.type = JsonInt(item, "msgtype");
  entry.code = JsonInt(item, "code");
  entry.title = item.contains("title") ? JsonText(item["title"]) : "";
  entry.description = item.contains("desc") ? JsonText(item["desc"]) : "";
  return entry;
}

}  // namespace

std::string RwsErrorMessage(const std::string& body) {
  const Json json = Json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (json.is_object() && json.contains("status") && json["status"].is_object() &&
      json["status"].contains("msg")) {
    return JsonText(json["status"]["msg"]);
  }
  return body.substr(0, kQuotedBodyChars);
}

StatusOr<std::unique_ptr<RwsClient>> RwsClient::Create(const RwsClientOptions& options) {
  if (options.robotware != 6 && options.robotware != 7) {
    return InvalidArgument("robotware {} is not 6 or 7", options.robotware);
  }
  if (!std::isfinite(options.timeout_s) || options.timeout_s <= 0.0) {
    return InvalidArgument("timeout {} s is not positive", options.timeout_s);
  }
  InitCurlOnce();
  std::unique_ptr<RwsClient> client(new RwsClient(options));
  client->curl_ = curl_easy_init();
  if (client->curl_ == nullptr) {
    return IoError("libcurl could not create a handle");
  }
  CURL* curl = static_cast<CURL*>(client->curl_);
  const long timeout_ms = std::lround(options.timeout_s * 1000.0);
  curl_easy_setopt(curl, CURLOPT_NOSIGNAL, 1L);
  curl_easy_setopt(curl, CURLOPT_TIMEOUT_MS, timeout_ms);
  curl_easy_setopt(curl, CURLOPT_CONNECTTIMEOUT_MS, timeout_ms);
  curl_easy_setopt(curl, CURLOPT_COOKIEFILE, "");  // keep the session cookies
  curl_easy_setopt(curl, CURLOPT_USERNAME, options.user.c_str());
  curl_easy_setopt(curl, CURLOPT_PASSWORD, options.password.c_str());
  curl_easy_setopt(curl, CURLOPT_HTTPAUTH,
                   options.robotware == 7 ? CURLAUTH_BASIC : CURLAUTH_DIGEST);
  curl_easy_setopt(curl, CURLOPT_SSL_VERIFYPEER, options.verify_tls ? 1L : 0L);
  curl_easy_setopt(curl, CURLOPT_SSL_VERIFYHOST, options.verify_tls ? 2L : 0L);
  curl_easy_setopt(curl, CURLOPT_WRITEFUNCTION, &AppendBody);
  return client;
}

RwsClient::~RwsClient() {
  if (curl_ != nullptr) {
    curl_easy_cleanup(static_cast<CURL*>(curl_));
  }
}

StatusOr<RwsClient::Response> RwsClient::Send(const std::string& method, const std::string& path,
                                              const std::string& body) {
  CURL* curl = static_cast<CURL*>(curl_);
  const bool rw7 = options_.robotware == 7;
  const std::string url =
      fmt::format("{}://{}:{}{}", rw7 ? "https" : "http", options_.host, options_.port, path);
  Response response;
  curl_easy_setopt(curl, CURLOPT_URL, url.c_str());
  curl_easy_setopt(curl, CURLOPT_WRITEDATA, &response.body);
  curl_easy_setopt(curl, CURLOPT_CUSTOMREQUEST, nullptr);
  if (method == "GET" || method == "DELETE") {
    curl_easy_setopt(curl, CURLOPT_HTTPGET, 1L);
  } else {
    curl_easy_setopt(curl, CURLOPT_POSTFIELDS, body.c_str());
    curl_easy_setopt(curl, CURLOPT_POSTFIELDSIZE, static_cast<long>(body.size()));
  }
  if (method != "GET" && method != "POST") {
    curl_easy_setopt(curl, CURLOPT_CUSTOMREQUEST, method.c_str());
  }
  curl_slist* headers = nullptr;
  headers = curl_slist_append(
      headers, rw7 ? "Accept: application/hal+json;v=2.0" : "Accept: application/hal+json");
  headers = curl_slist_append(
      headers, method == "PUT" ? "Content-Type: text/plain"
                               : (rw7 ? "Content-Type: application/x-www-form-urlencoded;v=2.0"
                                      : "Content-Type: application/x-www-form-urlencoded"));
  curl_easy_setopt(curl, CURLOPT_HTTPHEADER, headers);
  const CURLcode result = curl_easy_perform(curl);
  curl_easy_setopt(curl, CURLOPT_HTTPHEADER, nullptr);
  curl_slist_free_all(headers);
  if (result == CURLE_OPERATION_TIMEDOUT) {
    return IoError("no answer within {} s to {} {} (timeout_s)", options_.timeout_s, method, path);
  }
  if (result == CURLE_PEER_FAILED_VERIFICATION || result == CURLE_SSL_CACERT_BADFILE) {
    return FailedPrecondition(
        "the controller's certificate is not trusted (verify_tls) on {} {}: {}", method, path,
        curl_easy_strerror(result));
  }
  if (result != CURLE_OK) {
    return IoError("connection lost during {} {}: {}", method, path, curl_easy_strerror(result));
  }
  curl_easy_getinfo(curl, CURLINFO_RESPONSE_CODE, &response.code);
  if (response.code == 401) {
    return FailedPrecondition("wrong user or password (HTTP 401 for user '{}' on {} {})",
                              options_.user, method, path);
  }
  return response;
}

Status RwsClient::Call(const std::string& method, const std::string& path,
                       const std::string& body) {
  StatusOr<Response> response = Send(method, path, body);
  if (!response.ok()) {
    return response.status();
  }
  if (response->code < 200 || response->code >= 300) {
    return FailedPrecondition("{} {}: HTTP {}: {}", method, path, response->code,
                              RwsErrorMessage(response->body));
  }
  return Status::Ok();
}

StatusOr<std::string> RwsClient::StateField(const std::string& path, const std::string& field) {
  StatusOr<Response> response = Send("GET", path);
  if (!response.ok()) {
    return response.status();
  }
  if (response->code != 200) {
    return FailedPrecondition("GET {}: HTTP {}: {}", path, response->code,
                              RwsErrorMessage(response->body));
  }
  const Json json = Json::parse(response->body, nullptr, /*allow_exceptions=*/false);
  const Json* list = StateList(json);
  if (list == nullptr || list->empty() || !(*list)[0].contains(field)) {
    return ParseError("GET {}: no '{}' in the answer", path, field);
  }
  return JsonText((*list)[0][field]);
}

StatusOr<RwsControllerState> RwsClient::ReadState() {
  RwsControllerState state;
  StatusOr<std::string> ctrlstate =
      StateField(Path("/rw/panel/ctrlstate?json=1", "/rw/panel/ctrl-state"), "ctrlstate");
  if (!ctrlstate.ok()) {
    return ctrlstate.status();
  }
  StatusOr<std::string> opmode =
      StateField(Path("/rw/panel/opmode?json=1", "/rw/panel/opmode"), "opmode");
  if (!opmode.ok()) {
    return opmode.status();
  }
  StatusOr<std::string> ratio =
      StateField(Path("/rw/panel/speedratio?json=1", "/rw/panel/speedratio"), "speedratio");
  if (!ratio.ok()) {
    return ratio.status();
  }
  StatusOr<std::string> execution = ExecutionState();
  if (!execution.ok()) {
    return execution.status();
  }
  state.ctrlstate = *ctrlstate;
  state.opmode = *opmode;
  state.speed_ratio = std::atoi(ratio->c_str());
  state.execution = *execution;
  return state;
}

StatusOr<std::string> RwsClient::ExecutionState() {
  return StateField(Path("/rw/rapid/execution?json=1", "/rw/rapid/execution"), "ctrlexecstate");
}

Status RwsClient::RequestMastership() {
  return Call("POST", Path("/rw/mastership?action=request", "/rw/mastership/request"));
}

Status RwsClient::ReleaseMastership() {
  return Call("POST", Path("/rw/mastership?action=release", "/rw/mastership/release"));
}

Status RwsClient::UploadFile(const std::string& name, const std::string& contents) {
  return Call("PUT", "/fileservice/$HOME/" + name, contents);
}

StatusOr<std::string> RwsClient::ReadFile(const std::string& name) {
  const std::string path = "/fileservice/$HOME/" + name;
  StatusOr<Response> response = Send("GET", path);
  if (!response.ok()) {
    return response.status();
  }
  if (response->code != 200) {
    return NotFound("GET {}: HTTP {}: {}", path, response->code, RwsErrorMessage(response->body));
  }
  return response->body;
}

Status RwsClient::DeleteFile(const std::string& name) {
  const std::string path = "/fileservice/$HOME/" + name;
  StatusOr<Response> response = Send("DELETE", path);
  if (!response.ok()) {
    return response.status();
  }
  if (response->code != 404 && (response->code < 200 || response->code >= 300)) {
    return FailedPrecondition("DELETE {}: HTTP {}: {}", path, response->code,
                              RwsErrorMessage(response->body));
  }
  return Status::Ok();
}

Status RwsClient::LoadModule(const std::string& task, const std::string& file) {
  const std::string rw6 = "/rw/rapid/tasks/" + task + "?action=loadmod";
  const std::string rw7 = "/rw/rapid/tasks/" + task + "/loadmod";
  return Call("POST", Path(rw6.c_str(), rw7.c_str()), "modulepath=$HOME/" + file + "&replace=true");
}

Status RwsClient::UnloadModule(const std::string& task, const std::string& module) {
  const std::string rw6 = "/rw/rapid/tasks/" + task + "?action=unloadmod";
  const std::string rw7 = "/rw/rapid/tasks/" + task + "/unloadmod";
  return Call("POST", Path(rw6.c_str(), rw7.c_str()), "module=" + module);
}

Status RwsClient::ResetProgramPointer() {
  return Call("POST", Path("/rw/rapid/execution?action=resetpp", "/rw/rapid/execution/resetpp"));
}

Status RwsClient::StartExecution() {
  return Call("POST", Path("/rw/rapid/execution?action=start", "/rw/rapid/execution/start"),
              "regain=continue&execmode=continue&cycle=once&condition=none&stopatbp=disabled&"
              "alltaskbytsp=false");
}

Status RwsClient::StopExecution() {
  return Call("POST", Path("/rw/rapid/execution?action=stop", "/rw/rapid/execution/stop"),
              "stopmode=stop&usetsp=normal");
}

StatusOr<std::vector<RwsElogEntry>> RwsClient::ReadElog() {
  const std::string path = Path("/rw/elog/0?lang=en&json=1", "/rw/elog/0?lang=en");
  StatusOr<Response> response = Send("GET", path);
  if (!response.ok()) {
    return response.status();
  }
  if (response->code != 200) {
    return FailedPrecondition("GET {}: HTTP {}: {}", path, response->code,
                              RwsErrorMessage(response->body));
  }
  const Json json = Json::parse(response->body, nullptr, /*allow_exceptions=*/false);
  const Json* list = StateList(json);
  if (list == nullptr) {
    return ParseError("GET {}: no messages in the answer", path);
  }
  std::vector<RwsElogEntry> entries;
  for (const Json& item : *list) {
    entries.push_back(ElogEntry(item));
  }
  return entries;
}

}  // namespace vilc
