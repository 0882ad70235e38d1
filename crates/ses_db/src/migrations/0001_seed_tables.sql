-- Schema version 1: the seed's tables (seed Table 1), with the columns its text describes.

-- Key-value facts about the run: schema version, scenario, options, seed, status.
CREATE TABLE meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
);

-- The dome: one row a node (the seed's Nodes table). `i` is the ring from the zenith, `j`
-- the rank by azimuth within it; `neighbours` is a JSON array of node ids.
CREATE TABLE nodes (
    id         INTEGER PRIMARY KEY,
    i          INTEGER NOT NULL,
    j          INTEGER NOT NULL,
    az         REAL NOT NULL,
    el         REAL NOT NULL,
    neighbours TEXT NOT NULL
);

-- Every event ever registered (the seed's SES table). Rows are never deleted: an expired
-- event keeps its row with `purged_at` set. Angles in degrees, times in seconds; `tags` is
-- a JSON array; `el` is NULL for a one-dimensional event. `age_limit` is the limit at
-- registration (binding rules may change it later: see `event_changes`). `spread` names the
-- event's row of `kernels`.
CREATE TABLE ses (
    id                INTEGER PRIMARY KEY,
    spm               TEXT NOT NULL,
    sensor            TEXT NOT NULL,
    identifier        TEXT,
    tags              TEXT NOT NULL,
    az                REAL NOT NULL,
    el                REAL,
    range             REAL,
    verge             REAL,
    node              INTEGER NOT NULL REFERENCES nodes(id),
    t_detect          REAL NOT NULL,
    t_registered      REAL NOT NULL,
    latency           REAL NOT NULL,
    age_limit         REAL NOT NULL,
    confidence        REAL NOT NULL,
    habituation_count INTEGER NOT NULL,
    habituation       REAL NOT NULL,
    source            TEXT,
    spread            INTEGER NOT NULL,
    purged_at         REAL
);
CREATE INDEX ses_by_node ON ses(node);
CREATE INDEX ses_by_spm ON ses(spm, id);
CREATE INDEX ses_by_time ON ses(t_registered);

-- Free key-value attributes of events.
CREATE TABLE attributes (
    event INTEGER NOT NULL REFERENCES ses(id),
    key   TEXT NOT NULL,
    value TEXT NOT NULL,
    PRIMARY KEY (event, key)
) WITHOUT ROWID;

-- The History table: each SPM's last registered event, as the pre-filter compares the next
-- one with it (habituation). `band` is the confidence band, `count` the habituation count.
CREATE TABLE history (
    spm        TEXT PRIMARY KEY,
    event      INTEGER NOT NULL REFERENCES ses(id),
    node       INTEGER NOT NULL,
    identifier TEXT,
    band       INTEGER NOT NULL,
    t_detect   REAL NOT NULL,
    t_posted   REAL NOT NULL,
    count      INTEGER NOT NULL
);

-- Spreads: the kernel weight at each node a spread reaches. A table spread (most events) is
-- shared by every event registered at the same node with the same kernel; a band has its own.
CREATE TABLE kernels (
    spread INTEGER NOT NULL,
    node   INTEGER NOT NULL,
    weight REAL NOT NULL,
    PRIMARY KEY (spread, node)
) WITHOUT ROWID;

-- Each event's multipliers from time `t` on: of incidence (H, or 1/H once boosted) and of
-- task relevance, and its habituation H. Written at registration and whenever a task change
-- or a binding changes them.
CREATE TABLE event_factors (
    event          INTEGER NOT NULL REFERENCES ses(id),
    t              REAL NOT NULL,
    incidence      REAL NOT NULL,
    task_relevance REAL NOT NULL,
    habituation    REAL NOT NULL,
    PRIMARY KEY (event, t)
) WITHOUT ROWID;

-- The seed's Activation table: what each event contributes at each node it reaches, from
-- time `t` on (undecayed incidence, task relevance, habituation). A node's salience at time
-- T is the sum, over the events live at T and each one's latest row at or before T, of
-- `incidence * decay + task_relevance` (decay = 1 - (T - t_detect) / age_limit, linear).
CREATE VIEW activation AS
SELECT f.event                    AS event,
       k.node                     AS node,
       f.t                        AS t,
       f.incidence * k.weight      AS incidence,
       f.task_relevance * k.weight AS task_relevance,
       f.habituation              AS habituation
FROM event_factors f
JOIN ses e ON e.id = f.event
JOIN kernels k ON k.spread = e.spread;

-- The seed's Task-Relevance table: every definition (`change` = 'define', with its words as
-- a JSON array) and every change of value (`change` = 'value'), in order.
CREATE TABLE task_relevance (
    row    INTEGER PRIMARY KEY,
    t      REAL,
    name   TEXT NOT NULL,
    words  TEXT,
    value  REAL,
    change TEXT NOT NULL CHECK (change IN ('define', 'value'))
);

-- The seed's Attention table: the salience of each node at each scan where it changed
-- (inhibition of return not applied); a node whose salience fell to 0 gets one row of 0.
CREATE TABLE attention (
    t        REAL NOT NULL,
    node     INTEGER NOT NULL,
    salience REAL NOT NULL,
    PRIMARY KEY (t, node)
) WITHOUT ROWID;

-- The focus of attention whenever the winning node changes (the stream's `foa` lines;
-- `node` NULL when nothing is salient), and its contributors with their shares.
CREATE TABLE focus (
    id       INTEGER PRIMARY KEY,
    t        REAL NOT NULL,
    node     INTEGER,
    az       REAL,
    el       REAL,
    salience REAL NOT NULL
);
CREATE INDEX focus_by_time ON focus(t);
CREATE TABLE focus_contributors (
    focus INTEGER NOT NULL REFERENCES focus(id),
    event INTEGER NOT NULL REFERENCES ses(id),
    share REAL NOT NULL,
    PRIMARY KEY (focus, event)
) WITHOUT ROWID;

-- The bound group at the focus whenever it changes (the stream's `binding` lines; `node`
-- NULL when nothing is bound any more), and its events.
CREATE TABLE bindings (
    id      INTEGER PRIMARY KEY,
    t       REAL NOT NULL,
    node    INTEGER,
    t_first REAL,
    t_last  REAL
);
CREATE TABLE binding_events (
    binding INTEGER NOT NULL REFERENCES bindings(id),
    event   INTEGER NOT NULL REFERENCES ses(id),
    PRIMARY KEY (binding, event)
) WITHOUT ROWID;

-- Robonaut's robot position table: each joint's position (radians, or metres) from time
-- `t` on, written at the scans where it changed.
CREATE TABLE robot_pose (
    t        REAL NOT NULL,
    joint    TEXT NOT NULL,
    position REAL NOT NULL,
    PRIMARY KEY (joint, t)
) WITHOUT ROWID;
