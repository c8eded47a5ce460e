//! iceoryx2 0.10 shared-memory transport: one publish-subscribe `[f64]` service per direction,
//! one event service per reader for wake-ups (DATA) and heartbeats, QoS sized to 3 payloads per
//! channel, zero-copy loans, liveness by heartbeat timeout. Layout and rules: PROTOCOL.md.

use crate::error::{CouplingError, Result};
pub use crate::message::{Loan, Received};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event as ev_factory, publish_subscribe as ps_factory};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Event id of "a message was sent".
pub const EVENT_DATA: usize = 1;
/// Event id of a heartbeat.
pub const EVENT_HEARTBEAT: usize = 2;
/// Interval between heartbeats.
pub const HEARTBEAT_INTERVAL: Duration = Duration::from_millis(250);
/// Samples each publisher preallocates: subscriber buffer 1 + borrowed 1 + loaned 1.
pub const SAMPLES_PER_CHANNEL: u64 = 3;

/// Which process this is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The DEM process.
    Dem,
    /// The fluid process (OpenFOAM or Rust-native).
    Fluid,
}

impl Side {
    /// "dem" or "fluid".
    pub fn name(self) -> &'static str {
        match self {
            Side::Dem => "dem",
            Side::Fluid => "fluid",
        }
    }
    /// The other side.
    pub fn peer(self) -> Side {
        match self {
            Side::Dem => Side::Fluid,
            Side::Fluid => Side::Dem,
        }
    }
    /// Protocol code: 1 DEM, 2 fluid.
    pub fn code(self) -> f64 {
        match self {
            Side::Dem => 1.0,
            Side::Fluid => 2.0,
        }
    }
}

/// Settings of a channel.
#[derive(Debug, Clone)]
pub struct ChannelConfig {
    /// Run name: letters, digits, `_` and `-`, 1 to 64 characters. Both sides use the same.
    pub run: String,
    /// This process's side.
    pub side: Side,
    /// Largest message this side sends (f64 words).
    pub max_send_len: usize,
    /// Largest message the peer sends (f64 words), for the /dev/shm check only.
    pub max_recv_len: usize,
    /// Longest silence from the peer (no data, no heartbeat) before giving up.
    pub peer_timeout: Duration,
    /// Longest wait for the peer to appear at start.
    pub connect_timeout: Duration,
}

pub(crate) fn transport_err(operation: &'static str, e: impl std::fmt::Debug) -> CouplingError {
    CouplingError::Transport {
        operation,
        detail: format!("{e:?}"),
    }
}

fn service_name(run: &str, leaf: &str) -> Result<ServiceName> {
    let s = format!("jetbed/{run}/{leaf}");
    ServiceName::new(&s).map_err(|e| transport_err("service name", e))
}

fn node_name(run: &str, what: &str) -> Result<NodeName> {
    NodeName::new(&format!("jetbed-{run}-{what}")).map_err(|e| transport_err("node name", e))
}

fn create_node(name: &NodeName) -> Result<Node<ipc::Service>> {
    NodeBuilder::new()
        .name(name)
        // The library never installs signal handlers (C ABI users have their own).
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| transport_err("create node", e))
}

fn open_event(
    node: &Node<ipc::Service>,
    name: &ServiceName,
) -> Result<ev_factory::PortFactory<ipc::Service>> {
    node.service_builder(name)
        .event()
        .max_notifiers(2)
        .max_listeners(1)
        .max_nodes(4)
        .open_or_create()
        .map_err(|e| transport_err("open event service", e))
}

fn open_pubsub(
    node: &Node<ipc::Service>,
    name: &ServiceName,
) -> Result<ps_factory::PortFactory<ipc::Service, [f64], ()>> {
    node.service_builder(name)
        .publish_subscribe::<[f64]>()
        .max_publishers(1)
        .max_subscribers(1)
        .subscriber_max_buffer_size(1)
        .subscriber_max_borrowed_samples(1)
        .history_size(0)
        .enable_safe_overflow(true)
        .max_nodes(4)
        .open_or_create()
        .map_err(|e| transport_err("open publish-subscribe service", e))
}

/// Whether `run` may name a coupled run: 1-64 letters, digits, '_' or '-' (it names the
/// channels' services and a launcher's run folder).
pub fn is_valid_run_name(run: &str) -> bool {
    (1..=64).contains(&run.len())
        && run
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// Free bytes in /dev/shm (statvfs).
///
/// # Errors
/// [`CouplingError::Transport`] if statvfs fails.
pub fn shm_free_bytes() -> Result<u64> {
    let path = c"/dev/shm";
    let mut st = std::mem::MaybeUninit::<libc::statvfs>::uninit();
    // SAFETY: path is a valid C string, st points to writable memory of the right type.
    let rc = unsafe { libc::statvfs(path.as_ptr(), st.as_mut_ptr()) };
    if rc != 0 {
        return Err(transport_err(
            "statvfs /dev/shm",
            std::io::Error::last_os_error(),
        ));
    }
    // SAFETY: statvfs returned 0, so it filled the struct.
    let st = unsafe { st.assume_init() };
    #[allow(clippy::unnecessary_cast)] // the field types differ between libc targets
    let free = st.f_bavail as u64 * st.f_frsize as u64;
    Ok(free)
}

/// Bytes of shared memory both directions of a channel map: 3 payloads each, plus 1 MiB for
/// headers and management structures.
pub fn shm_needed_bytes(max_send_len: usize, max_recv_len: usize) -> u64 {
    SAMPLES_PER_CHANNEL * 8 * (max_send_len as u64 + max_recv_len as u64) + (1 << 20)
}

struct Heartbeat {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
}

impl Heartbeat {
    fn spawn(run: &str, side: Side, target: ServiceName) -> Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let stop2 = stop.clone();
        let name = node_name(run, &format!("{}-heartbeat", side.name()))?;
        let (tx, rx) = mpsc::channel::<Result<()>>();
        let handle = std::thread::Builder::new()
            .name(format!("coupling-heartbeat-{}", side.name()))
            .spawn(move || {
                let setup = (|| -> Result<_> {
                    let node = create_node(&name)?;
                    let ev = open_event(&node, &target)?;
                    let notifier = ev
                        .notifier_builder()
                        .create()
                        .map_err(|e| transport_err("create heartbeat notifier", e))?;
                    Ok((node, ev, notifier))
                })();
                let (_node, _ev, notifier) = match setup {
                    Ok(v) => {
                        let _ = tx.send(Ok(()));
                        v
                    }
                    Err(e) => {
                        let _ = tx.send(Err(e));
                        return;
                    }
                };
                while !stop2.load(Ordering::Acquire) {
                    let _ = notifier.notify_with_custom_event_id(EventId::new(EVENT_HEARTBEAT));
                    // Sleeps the interval; Drop unparks it to stop at once.
                    std::thread::park_timeout(HEARTBEAT_INTERVAL);
                }
            })
            .map_err(|e| transport_err("spawn heartbeat thread", e))?;
        match rx.recv() {
            Ok(Ok(())) => Ok(Self {
                stop,
                handle: Some(handle),
            }),
            Ok(Err(e)) => {
                let _ = handle.join();
                Err(e)
            }
            Err(e) => Err(transport_err("heartbeat thread start", e)),
        }
    }
}

impl Drop for Heartbeat {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(h) = self.handle.take() {
            h.thread().unpark();
            let _ = h.join();
        }
    }
}

/// One side's end of the two-way channel.
pub struct Channel {
    side: Side,
    peer_timeout: Duration,
    last_step: std::cell::Cell<Option<u64>>,
    // Field order is drop order: ports before services before the node.
    heartbeat: Option<Heartbeat>,
    publisher: Publisher<ipc::Service, [f64], ()>,
    subscriber: Subscriber<ipc::Service, [f64], ()>,
    notifier: Notifier<ipc::Service>,
    listener: Listener<ipc::Service>,
    _pub_service: ps_factory::PortFactory<ipc::Service, [f64], ()>,
    _sub_service: ps_factory::PortFactory<ipc::Service, [f64], ()>,
    _own_ev: ev_factory::PortFactory<ipc::Service>,
    _peer_ev: ev_factory::PortFactory<ipc::Service>,
    _node: Node<ipc::Service>,
}

impl std::fmt::Debug for Channel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Channel")
            .field("side", &self.side)
            .field("last_step", &self.last_step.get())
            .finish()
    }
}

impl Channel {
    /// Opens this side's end: checks /dev/shm, cleans up dead nodes, creates the ports, starts
    /// the heartbeat and waits for the peer to connect.
    ///
    /// # Errors
    /// [`CouplingError::SharedMemoryTooSmall`], [`CouplingError::OutOfRange`] for a bad run
    /// name, [`CouplingError::PeerLost`] if the peer does not appear within `connect_timeout`,
    /// [`CouplingError::Transport`] for iceoryx2 failures.
    pub fn open(cfg: &ChannelConfig) -> Result<Self> {
        if !is_valid_run_name(&cfg.run) {
            return Err(CouplingError::Protocol(format!(
                "run name '{}' is not allowed: use 1-64 letters, digits, '_' or '-'",
                cfg.run
            )));
        }
        let needed = shm_needed_bytes(cfg.max_send_len, cfg.max_recv_len);
        let available = shm_free_bytes()?;
        if available < needed {
            return Err(CouplingError::SharedMemoryTooSmall { available, needed });
        }
        // iceoryx2 warns on stderr that it found no config file (the defaults are what we
        // want); keep its log to errors unless IOX2_LOG_LEVEL says otherwise.
        static LOG_ONCE: std::sync::Once = std::sync::Once::new();
        LOG_ONCE.call_once(|| set_log_level_from_env_or(LogLevel::Error));
        let side = cfg.side;
        let node = create_node(&node_name(&cfg.run, side.name())?)?;
        // Remove what processes killed earlier (kill -9) left behind, before opening services
        // whose port limits their stale ports would otherwise fill.
        let _ = node.try_cleanup_dead_nodes();
        let (own_leaf, peer_leaf, own_ev_leaf, peer_ev_leaf) = match side {
            Side::Dem => ("dem_to_fluid", "fluid_to_dem", "to_dem_ev", "to_fluid_ev"),
            Side::Fluid => ("fluid_to_dem", "dem_to_fluid", "to_fluid_ev", "to_dem_ev"),
        };
        let own_ev = open_event(&node, &service_name(&cfg.run, own_ev_leaf)?)?;
        let peer_ev_name = service_name(&cfg.run, peer_ev_leaf)?;
        let peer_ev = open_event(&node, &peer_ev_name)?;
        let listener = own_ev
            .listener_builder()
            .create()
            .map_err(|e| transport_err("create listener", e))?;
        let notifier = peer_ev
            .notifier_builder()
            .create()
            .map_err(|e| transport_err("create notifier", e))?;
        let pub_service = open_pubsub(&node, &service_name(&cfg.run, own_leaf)?)?;
        let sub_service = open_pubsub(&node, &service_name(&cfg.run, peer_leaf)?)?;
        let subscriber = sub_service
            .subscriber_builder()
            .buffer_size(1)
            .create()
            .map_err(|e| transport_err("create subscriber", e))?;
        let publisher = pub_service
            .publisher_builder()
            .initial_max_slice_len(cfg.max_send_len)
            .allocation_strategy(AllocationStrategy::Static)
            .max_loaned_samples(1)
            .create()
            .map_err(|e| transport_err("create publisher", e))?;
        let heartbeat = Heartbeat::spawn(&cfg.run, side, peer_ev_name)?;
        let start = Instant::now();
        loop {
            let peer_sub = pub_service.dynamic_config().number_of_subscribers() >= 1;
            let peer_pub = sub_service.dynamic_config().number_of_publishers() >= 1;
            if peer_sub && peer_pub {
                break;
            }
            if start.elapsed() > cfg.connect_timeout {
                return Err(CouplingError::PeerLost {
                    peer: side.peer().name(),
                    waited_s: start.elapsed().as_secs_f64(),
                    last_step: "none (peer never connected)".into(),
                });
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        publisher
            .update_connections()
            .map_err(|e| transport_err("update connections", e))?;
        Ok(Self {
            side,
            peer_timeout: cfg.peer_timeout,
            last_step: std::cell::Cell::new(None),
            heartbeat: Some(heartbeat),
            publisher,
            subscriber,
            notifier,
            listener,
            _pub_service: pub_service,
            _sub_service: sub_service,
            _own_ev: own_ev,
            _peer_ev: peer_ev,
            _node: node,
        })
    }

    /// This side.
    pub fn side(&self) -> Side {
        self.side
    }

    /// Records the last step both sides completed (shown if the peer is lost).
    pub fn set_last_completed_step(&self, step: Option<u64>) {
        self.last_step.set(step);
    }

    /// Loans a message of `len` words in shared memory.
    ///
    /// # Errors
    /// [`CouplingError::Transport`] if iceoryx2 cannot loan (e.g. `len` above the maximum).
    pub fn loan(&self, len: usize) -> Result<Loan<'_>> {
        let sample = self
            .publisher
            .loan_slice_uninit(len)
            .map_err(|e| transport_err("loan sample", e))?;
        Ok(Loan::shared_memory(sample, &self.notifier))
    }

    /// Waits for the next message; gives up after `peer_timeout` without data or heartbeat.
    ///
    /// # Errors
    /// [`CouplingError::PeerLost`] naming the peer and the last completed step;
    /// [`CouplingError::Transport`] for iceoryx2 failures.
    pub fn receive(&self) -> Result<Received> {
        let mut last_heard = Instant::now();
        let slice = HEARTBEAT_INTERVAL;
        loop {
            if let Some(sample) = self
                .subscriber
                .receive()
                .map_err(|e| transport_err("receive", e))?
            {
                return Ok(Received::SharedMemory(sample));
            }
            let mut heard = false;
            // An interrupted wait (EINTR) is just a short wait.
            let _ = self.listener.timed_wait(|_| heard = true, slice);
            if heard {
                last_heard = Instant::now();
            } else if last_heard.elapsed() > self.peer_timeout {
                return Err(CouplingError::PeerLost {
                    peer: self.side.peer().name(),
                    waited_s: last_heard.elapsed().as_secs_f64(),
                    last_step: self
                        .last_step
                        .get()
                        .map_or_else(|| "none".to_string(), |s| s.to_string()),
                });
            }
        }
    }
}

impl Drop for Channel {
    fn drop(&mut self) {
        // Stop the heartbeat first so the peer stops hearing us as soon as we go.
        self.heartbeat.take();
    }
}
