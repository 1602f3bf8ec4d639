"""One DDS domain on one network interface, with bounded waits: what the controller and the simulated
Go2 talk through (Cyclone DDS, the transport of Unitree's SDK 2).

The interface is named in Cyclone DDS's XML configuration, as unitree_sdk2_python's
`ChannelFactoryInitialize(domain, interface)` does: `lo` for a simulated robot on this machine, the
Ethernet interface wired to the Go2 for the real one (domain 0, Unitree's default). Readers and writers
are reliable; a reader keeps the last `depth` samples.
"""

import socket

from cyclonedds.core import DDSException, InstanceState, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.internal import InvalidSample
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

MAX_DOMAIN_ID = 232  # the highest domain id the DDS port mapping allows
DOMAINS = {}  # domain id → (interface, Domain) of this process


def _config(interface: str | None) -> str:
    interfaces = (f'<Interfaces><NetworkInterface name="{interface}"/></Interfaces>' if interface else
                  '<Interfaces><NetworkInterface autodetermine="true"/></Interfaces>')
    return f'<CycloneDDS><Domain Id="any"><General>{interfaces}</General></Domain></CycloneDDS>'


def _domain(domain: int, interface: str | None) -> Domain:
    """Cyclone DDS's `domain` on `interface`; a ValueError naming the interface where it cannot be used, as
    Cyclone DDS says only "Non specific error" (a name this machine lacks is refused before Cyclone DDS
    logs a line of its own)."""
    names = [name for _, name in socket.if_nameindex()]
    if interface is not None and interface not in names:
        raise ValueError(f"no network interface {interface!r} on this machine (it has {', '.join(names)})")
    try:
        return Domain(domain, _config(interface))
    except DDSException:
        raise ValueError(f"Cyclone DDS cannot start DDS domain {domain} on the network interface "
                         f"{interface or 'it picks'}: is it up, with an address?") from None


def _ns(seconds: float) -> int:
    return duration(seconds=max(0.0, seconds))


class Reader:
    """The samples of one topic, taken as they come; `wait` blocks at most `timeout_s`."""

    def __init__(self, participant, topic: Topic, depth: int):
        qos = Qos(Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.History.KeepLast(depth))
        self.reader = DataReader(participant, topic, qos)
        self.waitset = WaitSet(participant)
        self.waitset.attach(ReadCondition(self.reader, SampleState.NotRead | ViewState.Any | InstanceState.Any))

    def take(self) -> list:
        """Every new valid sample, oldest first (a writer's disposal is not a sample)."""
        return [s for s in self.reader.take(N=64) if not isinstance(s, InvalidSample)]

    def wait(self, timeout_s: float) -> bool:
        """True when a sample is waiting, after at most `timeout_s`."""
        return self.waitset.wait(_ns(timeout_s)) > 0

    def matched(self) -> int:
        return self.reader.get_subscription_matched_status().current_count


class Writer:
    def __init__(self, participant, topic: Topic):
        qos = Qos(Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.History.KeepLast(1))
        self.writer = DataWriter(participant, topic, qos)

    def write(self, message):
        self.writer.write(message)

    def matched(self) -> int:
        return self.writer.get_publication_matched_status().current_count


class Bus:
    """A DDS participant on `domain` through `interface` (None: Cyclone DDS picks one)."""

    def __init__(self, domain: int, interface: str | None):
        if not 0 <= domain <= MAX_DOMAIN_ID:
            raise ValueError(f"a DDS domain id is in 0…{MAX_DOMAIN_ID}, got {domain}")
        if domain not in DOMAINS:  # Cyclone DDS configures a domain once per process
            DOMAINS[domain] = (interface, _domain(domain, interface))
        elif DOMAINS[domain][0] != interface:
            raise ValueError(f"DDS domain {domain} runs on {DOMAINS[domain][0]} in this process, not {interface}")
        self.participant = DomainParticipant(domain)
        self.topics = {}

    def _topic(self, name: str, message_type) -> Topic:
        if name not in self.topics:
            self.topics[name] = Topic(self.participant, name, message_type)
        return self.topics[name]

    def reader(self, name: str, message_type, depth: int = 1) -> Reader:
        return Reader(self.participant, self._topic(name, message_type), depth)

    def writer(self, name: str, message_type) -> Writer:
        return Writer(self.participant, self._topic(name, message_type))
