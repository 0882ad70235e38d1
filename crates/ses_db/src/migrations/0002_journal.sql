-- Schema version 2: what makes the database a journal (refusals, warnings, committed scans)
-- and what a restore reads besides the seed's tables.

-- Inputs the SES refused (the stream's `rejected` lines).
CREATE TABLE rejected (
    t           REAL NOT NULL,
    spm         TEXT NOT NULL,
    reason_kind TEXT NOT NULL,
    reason      TEXT NOT NULL
);

-- What the loaders repaired or ignored while setting up the world (the stream's `warning`
-- lines).
CREATE TABLE warnings (
    t       REAL NOT NULL,
    message TEXT NOT NULL
);

-- Each attention scan, committed with everything that happened up to it: a database left by
-- a run that was killed holds every scan listed here.
CREATE TABLE scans (
    t REAL PRIMARY KEY
);

-- Changes binding made to a live event from time `t` on: its age limit, whether its
-- habituation was boosted, which age rules have applied (a bit mask).
CREATE TABLE event_changes (
    event             INTEGER NOT NULL REFERENCES ses(id),
    t                 REAL NOT NULL,
    age_limit         REAL NOT NULL,
    boosted           INTEGER NOT NULL,
    applied_age_rules INTEGER NOT NULL,
    PRIMARY KEY (event, t)
) WITHOUT ROWID;

-- The rest of the SES's state from time `t` on, as JSON, whenever it changes: `inhibition`
-- (inhibited regions and the dwell being timed), `decay_classes` (exponential decay's
-- reference times), `decay_epochs` (linear decay's per-node epochs, a multiple of 1,024 s;
-- 0 unless listed).
CREATE TABLE restore_state (
    t     REAL NOT NULL,
    kind  TEXT NOT NULL,
    value TEXT NOT NULL
);
CREATE INDEX restore_state_by_kind ON restore_state(kind, t);

-- A view for the seed's question "where was the robot when this was registered": each
-- event beside the joint positions in force at its registration.
CREATE VIEW event_pose AS
SELECT e.id AS event, p.joint AS joint, p.position AS position
FROM ses e
JOIN robot_pose p ON p.t = (
    SELECT MAX(q.t) FROM robot_pose q WHERE q.joint = p.joint AND q.t <= e.t_registered
);
