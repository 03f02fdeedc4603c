//! Fan-out of processed frames to many clients through bounded per-client
//! queues. Publishing never blocks: when a client's queue is full the newest
//! frame is dropped *for that client only* and counted, so every gap in the
//! sequence a client sees is an accounted drop. Clients whose receiver is gone
//! are removed on the next publish (or at once when their handle drops).

use crate::frame::Frame;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Instant;
use tokio::sync::mpsc;

/// What a client asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Profile,
    Raw,
    Both,
}

impl Kind {
    pub fn wants_raw(self) -> bool {
        matches!(self, Kind::Raw | Kind::Both)
    }
    pub fn wants_profile(self) -> bool {
        matches!(self, Kind::Profile | Kind::Both)
    }
}

/// One frame for one client, with the client's drop count at enqueue time.
pub struct Delivery {
    pub frame: Arc<Frame>,
    /// Frames dropped for this client before this one.
    pub dropped_before: u64,
}

#[derive(Default, Debug)]
pub struct ClientCounters {
    pub sent: AtomicU64,
    pub dropped: AtomicU64,
}

struct Entry {
    tx: mpsc::Sender<Delivery>,
    counters: Arc<ClientCounters>,
    info: ClientInfo,
}

/// Static description of a client.
#[derive(Clone, Debug)]
pub struct ClientInfo {
    pub peer: String,
    pub rpc: &'static str,
    pub kind: Kind,
    pub capacity: usize,
    pub connected: Instant,
}

/// A snapshot of one client for status.
#[derive(Clone, Debug)]
pub struct ClientSnapshot {
    pub id: u64,
    pub info: ClientInfo,
    pub sent: u64,
    pub dropped: u64,
    pub queued: usize,
}

#[derive(Default)]
struct Inner {
    clients: BTreeMap<u64, Entry>,
    next_id: u64,
    total_clients: u64,
    departed_sent: u64,
    departed_dropped: u64,
    closed: bool,
}

pub struct Hub {
    inner: Mutex<Inner>,
    /// Signalled when the set of clients changes (the acquisition thread waits
    /// on it while nobody listens).
    pub demand: Condvar,
    pub demand_lock: Mutex<()>,
    max_clients: usize,
}

/// A subscription; dropping it unsubscribes.
pub struct Subscription {
    pub id: u64,
    pub rx: mpsc::Receiver<Delivery>,
    pub counters: Arc<ClientCounters>,
    hub: Arc<Hub>,
}

impl Drop for Subscription {
    fn drop(&mut self) {
        self.hub.remove(self.id);
    }
}

#[derive(Debug, PartialEq, Eq)]
pub struct TooManyClients(pub usize);

impl Hub {
    pub fn new(max_clients: usize) -> Arc<Hub> {
        Arc::new(Hub { inner: Mutex::default(), demand: Condvar::new(), demand_lock: Mutex::new(()), max_clients })
    }

    pub fn subscribe(self: &Arc<Self>, info: ClientInfo) -> Result<Subscription, TooManyClients> {
        let capacity = info.capacity.max(1);
        let (tx, rx) = mpsc::channel(capacity);
        let counters = Arc::new(ClientCounters::default());
        let id = {
            let mut g = self.inner.lock().unwrap();
            if g.closed || g.clients.len() >= self.max_clients {
                return Err(TooManyClients(self.max_clients));
            }
            g.next_id += 1;
            g.total_clients += 1;
            let id = g.next_id;
            g.clients.insert(id, Entry { tx, counters: counters.clone(), info: ClientInfo { capacity, ..info } });
            id
        };
        let _g = self.demand_lock.lock().unwrap();
        self.demand.notify_all();
        Ok(Subscription { id, rx, counters, hub: self.clone() })
    }

    fn remove(&self, id: u64) {
        let mut g = self.inner.lock().unwrap();
        if let Some(e) = g.clients.remove(&id) {
            g.departed_sent += e.counters.sent.load(Ordering::Relaxed);
            g.departed_dropped += e.counters.dropped.load(Ordering::Relaxed);
        }
    }

    /// Ends every subscription (their streams finish) and refuses new ones:
    /// used at shutdown so graceful connection draining completes.
    pub fn close_all(&self) {
        let mut g = self.inner.lock().unwrap();
        g.closed = true;
        let ids: Vec<u64> = g.clients.keys().copied().collect();
        for id in ids {
            if let Some(e) = g.clients.remove(&id) {
                g.departed_sent += e.counters.sent.load(Ordering::Relaxed);
                g.departed_dropped += e.counters.dropped.load(Ordering::Relaxed);
            }
        }
    }

    pub fn client_count(&self) -> usize {
        self.inner.lock().unwrap().clients.len()
    }

    /// Offers `frame` to every client without waiting; returns how many took it.
    pub fn publish(&self, frame: &Arc<Frame>) -> usize {
        let mut g = self.inner.lock().unwrap();
        let mut gone = Vec::new();
        let mut taken = 0;
        for (&id, e) in g.clients.iter() {
            let dropped_before = e.counters.dropped.load(Ordering::Relaxed);
            match e.tx.try_send(Delivery { frame: frame.clone(), dropped_before }) {
                Ok(()) => taken += 1,
                Err(mpsc::error::TrySendError::Full(_)) => {
                    e.counters.dropped.fetch_add(1, Ordering::Relaxed);
                }
                Err(mpsc::error::TrySendError::Closed(_)) => gone.push(id),
            }
        }
        for id in gone {
            if let Some(e) = g.clients.remove(&id) {
                g.departed_sent += e.counters.sent.load(Ordering::Relaxed);
                g.departed_dropped += e.counters.dropped.load(Ordering::Relaxed);
            }
        }
        taken
    }

    pub fn snapshot(&self) -> Vec<ClientSnapshot> {
        let g = self.inner.lock().unwrap();
        g.clients
            .iter()
            .map(|(&id, e)| ClientSnapshot {
                id,
                info: e.info.clone(),
                sent: e.counters.sent.load(Ordering::Relaxed),
                dropped: e.counters.dropped.load(Ordering::Relaxed),
                queued: e.info.capacity - e.tx.capacity(),
            })
            .collect()
    }

    /// (clients ever, sent over all clients, dropped over all clients)
    pub fn totals(&self) -> (u64, u64, u64) {
        let g = self.inner.lock().unwrap();
        let live_sent: u64 = g.clients.values().map(|e| e.counters.sent.load(Ordering::Relaxed)).sum();
        let live_dropped: u64 = g.clients.values().map(|e| e.counters.dropped.load(Ordering::Relaxed)).sum();
        (g.total_clients, g.departed_sent + live_sent, g.departed_dropped + live_dropped)
    }
}
