#include "powderdem/server/server.hpp"

#include <google/protobuf/stubs/logging.h>
#include <unistd.h>

#include <optional>

#include <zmq.hpp>

#include "logging.hpp"
#include "powderdem/io/files.hpp"
#include "router_loop.hpp"
#include "transport/curve_auth.hpp"
#include "transport/peer_ledger.hpp"
#include "transport/publisher.hpp"
#include "transport/service_thread.hpp"

namespace powderdem::server {

namespace fs = std::filesystem;

namespace {

// Subscription messages are a topic prefix; anything longer is not a subscriber.
constexpr std::int64_t kMaxSubscriptionBytes = 4096;

struct CurveSetup {
  std::string secret_key;
  std::string public_key;
  std::vector<std::string> allowed_clients;
};

CurveSetup read_curve_setup(const ServerConfig& config) {
  try {
    CurveSetup setup{read_key_file(config.curve_secret_key_file),
                     read_key_file(config.curve_public_key_file),
                     read_allow_list(config.curve_allowed_clients_file)};
    if (curve_public_key_of(setup.secret_key) != setup.public_key) {
      throw std::runtime_error(config.curve_public_key_file.string() +
                               " is not the public key of " +
                               config.curve_secret_key_file.string());
    }
    return setup;
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
}

// The endpoint bound, as a client on this machine connects to it (a '*' port resolved, a wildcard
// address as loopback), or an error that says which socket failed.
std::string bind_socket(zmq::socket_t& socket, const std::string& endpoint, const char* role) {
  const BindTarget target = bind_target(endpoint);
  try {
    if (target.ipv6) socket.set(zmq::sockopt::ipv6, true);
    // On TCP the connection's PeerLedger bounds what is queued towards a peer, in bytes; a
    // high-water mark would drop, unseen, messages it has charged. ipc keeps ZeroMQ's.
    if (target.endpoint.starts_with("tcp://")) socket.set(zmq::sockopt::sndhwm, 0);
    socket.bind(target.endpoint);
  } catch (const zmq::error_t& e) {
    throw std::runtime_error(std::string("cannot bind the ") + role + " socket to " + endpoint +
                             ": " + e.what());
  }
  return connectable_endpoint(socket.get(zmq::sockopt::last_endpoint));
}

}  // namespace

struct Server::Impl {
  ServerConfig config;
  Logger logger;
  fs::path data_dir;
  ConnectionInfo connection;
  zmq::context_t context;  // before every socket and thread, so it outlives them
  std::optional<ZapHandler> zap;
  std::optional<ServiceThread> zap_thread;
  std::optional<Publisher> publisher;
  std::optional<ServiceThread> publisher_thread;
  std::optional<RouterLoop> router;
  std::optional<ServiceThread> router_thread;

  explicit Impl(ServerConfig c) : config(std::move(c)), logger(config.log_level) {
    validate_server_config(config);
    fs::create_directories(config.data_dir);
    data_dir = fs::canonical(config.data_dir);
    connection.file = data_dir / "connection.json";
    fs::remove(connection.file);  // a stale file must not lead clients to an old port

    std::optional<CurveSetup> curve;
    if (config.curve_enabled()) {
      curve = read_curve_setup(config);
      connection.curve_server_key = curve->public_key;
      zap.emplace(context, curve->allowed_clients, logger);
      zap_thread.emplace(context, "zap", [this](zmq::socket_t& control) { zap->run(control); });
      logger.info("curve on: " + std::to_string(curve->allowed_clients.size()) +
                  " allowed client keys");
    }

    zmq::socket_t stream(context, zmq::socket_type::xpub);
    zmq::socket_t requests(context, zmq::socket_type::router);
    if (curve) {
      make_curve_server(stream, curve->secret_key);
      make_curve_server(requests, curve->secret_key);
    }
    stream.set(zmq::sockopt::maxmsgsize, kMaxSubscriptionBytes);
    stream.set(zmq::sockopt::linger, 0);
    // Every subscription and unsubscription comes up, so that they can be counted per connection.
    stream.set(zmq::sockopt::xpub_verboser, 1);
    // Requests a little over the limit get a RESOURCE_EXHAUSTED reply; ZeroMQ drops the
    // connection of a peer that sends a frame over twice the limit without reading it.
    const std::size_t transport_limit =
        std::min<std::size_t>(config.max_message_bytes, std::size_t{1} << 61) * 2;
    requests.set(zmq::sockopt::maxmsgsize, static_cast<std::int64_t>(transport_limit));
    requests.set(zmq::sockopt::linger, 1000);  // so the reply to Shutdown still goes out
    // Watching the connections before binding, so that none is missed.
    PeerLedger request_peers(context, requests, "request",
                             {.max_unfinished_bytes = transport_limit,
                              .unfinished_limit_source = "twice --max-message-bytes",
                              .max_backlog_bytes = config.max_peer_backlog_bytes},
                             logger);
    PeerLedger subscribers(context, stream, "stream",
                           {.max_unfinished_bytes = 2 * kMaxSubscriptionBytes,
                            .unfinished_limit_source = "twice the subscription message limit",
                            .max_backlog_bytes = config.max_peer_backlog_bytes,
                            .max_subscriptions = config.max_subscriptions},
                           logger);
    connection.endpoint = bind_socket(requests, config.bind_endpoint, "request");
    connection.pub_endpoint = bind_socket(stream, config.pub_endpoint, "stream");

    publisher.emplace(context, std::move(stream), std::move(subscribers), logger);
    publisher_thread.emplace(context, "publisher",
                             [this](zmq::socket_t& control) { publisher->run(control); });
    router.emplace(context, std::move(requests), std::move(request_peers), config, data_dir,
                   logger);
    router_thread.emplace(context, "router",
                          [this](zmq::socket_t& control) { router->run(control); });

    io::replace_file(connection.file,
                     connection_json(connection, static_cast<long>(::getpid()), data_dir));
    logger.info("powderdemd " POWDERDEM_VERSION " serving " + connection.endpoint + ", stream " +
                connection.pub_endpoint + ", data " + data_dir.string());
  }

  void wait() {
    router_thread->join();
    // The runs have stopped, so nothing publishes any more.
    publisher_thread->request_stop();
    publisher_thread->join();
    if (zap_thread) {
      zap_thread->request_stop();
      zap_thread->join();
    }
  }

  ~Impl() {
    if (router_thread) {
      router_thread->request_stop();
      wait();
    }
    std::error_code ignored;
    fs::remove(connection.file, ignored);
  }
};

Server::Server(ServerConfig config) {
  // Undecodable requests are answered and logged once each; protobuf's own line per bad field
  // would only repeat that on stderr.
  google::protobuf::SetLogHandler(nullptr);
  impl_ = std::make_unique<Impl>(std::move(config));
}

Server::~Server() = default;

const ConnectionInfo& Server::connection() const { return impl_->connection; }

void Server::stop() { impl_->router_thread->request_stop(); }

bool Server::stopped() const { return impl_->router->stopped_serving(); }

void Server::wait() { impl_->wait(); }

int Server::live_runs() const { return impl_->router->live_runs(); }

}  // namespace powderdem::server
