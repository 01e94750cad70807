//! Typed iceoryx2 services under `sffr/<instance>/<topic>`.

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use msgs::messages::service_name;
use std::fmt::Debug;
use std::time::Duration;

/// What went wrong on the bus.
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    #[error("cannot create the iceoryx2 node '{node}': {why}")]
    Node { node: String, why: String },
    #[error("service '{service}': {why} (a process built with another message schema reports incompatible types)")]
    Service { service: String, why: String },
    #[error("port on '{service}': {why}")]
    Port { service: String, why: String },
    #[error("'{service}': {why}")]
    Io { service: String, why: String },
}

/// Samples a recorder's subscriber holds (every other subscriber holds
/// [`SUBSCRIBER_BUFFER`]): a lockstep mission runs ~50× real time, and the
/// recorder must not lose a sample while it encodes and compresses.
pub const RECORDER_BUFFER: usize = 2048;
pub const SUBSCRIBER_BUFFER: usize = 4;

pub type Pub<T> = Publisher<ipc::Service, T, ()>;
pub type Sub<T> = Subscriber<ipc::Service, T, ()>;
/// Wakes the other side (`*_ready` event services).
pub type Notify = Notifier<ipc::Service>;
/// Waits for the other side.
pub type Listen = Listener<ipc::Service>;

/// One process's connection to the bus.
pub struct Bus {
    pub node: Node<ipc::Service>,
    pub instance: String,
}

impl Bus {
    /// Create the node `<role>` and remove what dead processes left behind
    /// (iceoryx2 dead-node cleanup), so a start after a SIGKILL works.
    pub fn new(instance: &str, role: &str) -> Result<Self, BusError> {
        let err = |why: String| BusError::Node { node: role.to_string(), why };
        let name: NodeName = role.try_into().map_err(|e| err(format!("{e:?}")))?;
        let node = NodeBuilder::new().name(&name).create::<ipc::Service>().map_err(|e| err(format!("{e:?}")))?;
        let _ = node.try_cleanup_dead_nodes();
        Ok(Self { node, instance: instance.to_string() })
    }

    fn name(&self, topic: &str) -> Result<(String, ServiceName), BusError> {
        let s = service_name(&self.instance, topic);
        let n: ServiceName =
            s.as_str().try_into().map_err(|e| BusError::Service { service: s.clone(), why: format!("{e:?}") })?;
        Ok((s, n))
    }

    fn pubsub<T: ZeroCopySend + Debug + Copy + 'static>(
        &self,
        topic: &str,
    ) -> Result<(String, iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>), BusError>
    {
        let (s, n) = self.name(topic)?;
        let svc = self
            .node
            .service_builder(&n)
            .publish_subscribe::<T>()
            .history_size(1)
            .subscriber_max_buffer_size(RECORDER_BUFFER)
            .max_publishers(4)
            .max_subscribers(8)
            .max_nodes(16)
            .open_or_create()
            .map_err(|e| BusError::Service { service: s.clone(), why: format!("{e:?}") })?;
        Ok((s, svc))
    }

    /// Subscribers connected to `topic` now: how one process sees that
    /// another is ready (its subscribers exist), without parsing output.
    pub fn subscribers<T: ZeroCopySend + Debug + Copy + 'static>(&self, topic: &str) -> Result<usize, BusError> {
        use iceoryx2::service::port_factory::PortFactory;
        let (_, svc) = self.pubsub::<T>(topic)?;
        Ok(svc.dynamic_config().number_of_subscribers())
    }

    pub fn publisher<T: ZeroCopySend + Debug + Copy + 'static>(&self, topic: &str) -> Result<Pub<T>, BusError> {
        let (s, svc) = self.pubsub::<T>(topic)?;
        svc.publisher_builder().create().map_err(|e| BusError::Port { service: s, why: format!("{e:?}") })
    }

    pub fn subscriber<T: ZeroCopySend + Debug + Copy + 'static>(&self, topic: &str) -> Result<Sub<T>, BusError> {
        self.subscriber_with_buffer(topic, SUBSCRIBER_BUFFER)
    }

    /// A subscriber holding up to `buffer` samples (≤ [`RECORDER_BUFFER`]).
    pub fn subscriber_with_buffer<T: ZeroCopySend + Debug + Copy + 'static>(
        &self,
        topic: &str,
        buffer: usize,
    ) -> Result<Sub<T>, BusError> {
        let (s, svc) = self.pubsub::<T>(topic)?;
        svc.subscriber_builder()
            .buffer_size(buffer.min(RECORDER_BUFFER))
            .create()
            .map_err(|e| BusError::Port { service: s, why: format!("{e:?}") })
    }

    fn event(
        &self,
        topic: &str,
    ) -> Result<(String, iceoryx2::service::port_factory::event::PortFactory<ipc::Service>), BusError> {
        let (s, n) = self.name(topic)?;
        let svc = self
            .node
            .service_builder(&n)
            .event()
            .max_notifiers(4)
            .max_listeners(8)
            .max_nodes(16)
            .open_or_create()
            .map_err(|e| BusError::Service { service: s.clone(), why: format!("{e:?}") })?;
        Ok((s, svc))
    }

    pub fn notifier(&self, topic: &str) -> Result<Notifier<ipc::Service>, BusError> {
        let (s, svc) = self.event(topic)?;
        svc.notifier_builder().create().map_err(|e| BusError::Port { service: s, why: format!("{e:?}") })
    }

    pub fn listener(&self, topic: &str) -> Result<Listener<ipc::Service>, BusError> {
        let (s, svc) = self.event(topic)?;
        svc.listener_builder().create().map_err(|e| BusError::Port { service: s, why: format!("{e:?}") })
    }

    /// SIGINT or SIGTERM arrived (iceoryx2's signal handling).
    pub fn terminated(&self) -> bool {
        self.node.wait(Duration::ZERO).is_err()
    }
}

/// Loan a sample, write `value`, send.
pub fn send<T: ZeroCopySend + Debug + Copy + 'static>(p: &Pub<T>, value: T) -> Result<(), BusError> {
    let sample = p.loan_uninit().map_err(|e| BusError::Io { service: "publish".into(), why: format!("{e:?}") })?;
    sample
        .write_payload(value)
        .send()
        .map_err(|e| BusError::Io { service: "publish".into(), why: format!("{e:?}") })?;
    Ok(())
}

/// Every sample waiting, oldest first, handed to `f`.
pub fn drain<T: ZeroCopySend + Debug + Copy + 'static>(s: &Sub<T>, mut f: impl FnMut(T)) -> Result<(), BusError> {
    loop {
        match s.receive() {
            Ok(Some(sample)) => f(*sample),
            Ok(None) => return Ok(()),
            Err(e) => return Err(BusError::Io { service: "receive".into(), why: format!("{e:?}") }),
        }
    }
}

/// Lockstep's wait for the other process's answer: poll `s` for a sample
/// for at most `spin` (the answer usually comes within the other side's
/// compute time, while waking a blocked listener costs ~100-200 µs on an
/// idle core of this VM), then block on `l` for at most `timeout`. True if
/// a sample or a notification came. Lockstep only: a realtime loop never
/// spins (it would steal the other process's core). A sample found by
/// spinning leaves its notification pending, and the caller leaves it so:
/// while a listener has one pending, iceoryx2's notifier makes no system
/// call (the listener's notification state), so a cycle whose answer
/// comes within the spin costs neither side a send nor a drain. A stale
/// notification only makes a later wait return at once; the caller then
/// finds no sample and waits again.
pub fn spin_then_wait<T: ZeroCopySend + Debug + Copy + 'static>(
    s: &Sub<T>,
    l: &Listener<ipc::Service>,
    spin: Duration,
    timeout: Duration,
) -> Result<bool, BusError> {
    // Checked once even without a spin: a sample whose notification was
    // discarded must not wait for the timeout.
    let t = std::time::Instant::now();
    loop {
        if s.has_samples().map_err(|e| BusError::Io { service: "subscriber".into(), why: format!("{e:?}") })? {
            return Ok(true);
        }
        if t.elapsed() >= spin {
            break;
        }
        // Yield rather than pause: on a loaded machine the process we
        // wait for may need this core.
        std::thread::yield_now();
    }
    wait(l, timeout)
}

/// Drop the notifications pending on `l` without waiting: for a listener
/// whose descriptor is polled (level-triggered) beside another one.
pub fn discard_notifications(l: &Listener<ipc::Service>) {
    let _ = l.try_wait(|_| {});
}

/// Wait up to `timeout` for a notification; true if one came. A signal
/// ends the wait without one (false), as a timeout does: the caller
/// checks its stop flag, so SIGINT or SIGTERM stops a process cleanly
/// instead of failing it with the interrupted wait.
pub fn wait(l: &Listener<ipc::Service>, timeout: Duration) -> Result<bool, BusError> {
    use iceoryx2::port::listener::ListenerWaitError;
    let mut got = false;
    match l.timed_wait(|_| got = true, timeout) {
        Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(got),
        Err(e) => Err(BusError::Io { service: "listener".into(), why: format!("{e:?}") }),
    }
}

/// Wait until `deadline_ns` (CLOCK_MONOTONIC) at the latest for a
/// notification; true if one came. Unlike [`wait`] (iceoryx2's timed wait,
/// a socket receive timeout that Linux rounds up to whole scheduler ticks,
/// 4 ms at HZ = 250), the deadline is kept to the µs: `ppoll` on the
/// listener's descriptor.
pub fn wait_until(l: &Listener<ipc::Service>, deadline_ns: u64) -> Result<bool, BusError> {
    use iceoryx2::prelude::FileDescriptorBased;
    let left = deadline_ns.saturating_sub(crate::clock::mono_ns());
    // SAFETY: the listener's descriptor lives as long as `l`; only polled here.
    let fd = unsafe { l.file_descriptor().native_handle() };
    let mut p = libc::pollfd { fd, events: libc::POLLIN, revents: 0 };
    let ts = libc::timespec { tv_sec: (left / 1_000_000_000) as _, tv_nsec: (left % 1_000_000_000) as _ };
    // SAFETY: one valid pollfd and timespec for the duration of the call; no signal mask.
    let r = unsafe { libc::ppoll(&mut p, 1, &ts, std::ptr::null()) };
    if r <= 0 {
        return Ok(false); // timed out, or a signal: the caller checks its deadline
    }
    let mut got = false;
    l.try_wait(|_| got = true).map_err(|e| BusError::Io { service: "listener".into(), why: format!("{e:?}") })?;
    Ok(got)
}

/// Wait up to `timeout` for input on another descriptor (`fd`, e.g. a UDP
/// socket) or a notification on `l`, whichever comes first: which of the
/// two is ready. The notification is left pending.
pub fn wait_fd_or_notification(fd: std::os::fd::RawFd, l: &Listener<ipc::Service>, timeout: Duration) -> (bool, bool) {
    use iceoryx2::prelude::FileDescriptorBased;
    // SAFETY: the listener's descriptor lives as long as `l`; only polled here.
    let event_fd = unsafe { l.file_descriptor().native_handle() };
    let mut p = [
        libc::pollfd { fd, events: libc::POLLIN, revents: 0 },
        libc::pollfd { fd: event_fd, events: libc::POLLIN, revents: 0 },
    ];
    let ms = timeout.as_millis().min(i32::MAX as u128) as i32;
    // SAFETY: two valid pollfds for the duration of the call.
    if unsafe { libc::poll(p.as_mut_ptr(), 2, ms) } <= 0 {
        return (false, false);
    }
    (p[0].revents & libc::POLLIN != 0, p[1].revents & libc::POLLIN != 0)
}
