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
-- event's row of `kernels`; `incidence` and `task_relevance` are its multipliers at
-- registration (see `event_factors`). The indexes are made when the run ends (a run killed
-- before has none: its file reads the same, more slowly).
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
    incidence         REAL NOT NULL,
    task_relevance    REAL NOT NULL,
    purged_at         REAL
);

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

-- Changes of an event's multipliers after its registration (a task change, a habituation
-- boost), from time `t` on: of incidence (H, or 1/H once boosted) and of task relevance.
CREATE TABLE factor_changes (
    event          INTEGER NOT NULL REFERENCES ses(id),
    t              REAL NOT NULL,
    incidence      REAL NOT NULL,
    task_relevance REAL NOT NULL,
    PRIMARY KEY (event, t)
) WITHOUT ROWID;

-- Each event's multipliers from time `t` on: at registration, then at each change.
CREATE VIEW event_factors AS
SELECT id AS event, t_registered AS t, incidence, task_relevance, habituation FROM ses
UNION ALL
SELECT c.event, c.t, c.incidence, c.task_relevance, e.habituation FROM factor_changes c JOIN ses e ON e.id = c.event;

-- The seed's Activation table: what each event contributes at each node it reaches, from
-- time `t` on (undecayed incidence, task relevance, habituation). A node's salience at time
-- T is the sum, over the events live at T and each one's latest row at or before T, of
-- `incidence * decay + task_relevance` (decay = 1 - (T - t_detect) / age_limit, linear).
CREATE VIEW activation AS
SELECT f.event                     AS event,
       k.node                      AS node,
       f.t                         AS t,
       f.incidence * k.weight      AS incidence,
       f.task_relevance * k.weight AS task_relevance,
       f.habituation               AS habituation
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
-- Kept as one row a scan (a JSON object from node id to salience, which reads back to the
-- bit) and read through the view `attention`.
CREATE TABLE attention_scans (
    t         REAL PRIMARY KEY,
    saliences TEXT NOT NULL
);
CREATE VIEW attention AS
SELECT s.t AS t, CAST(j.key AS INTEGER) AS node, j.value AS salience
FROM attention_scans s, json_each(s.saliences) j;

-- The focus of attention whenever the winning node changes (the stream's `foa` lines;
-- `node` NULL when nothing is salient). `contributors` is the line's list as JSON, `[[event,
-- share], ...]`, largest share first; the view `focus_contributors` lists it a row each.
CREATE TABLE focus (
    id           INTEGER PRIMARY KEY,
    t            REAL NOT NULL,
    node         INTEGER,
    az           REAL,
    el           REAL,
    salience     REAL NOT NULL,
    contributors TEXT NOT NULL
);
CREATE INDEX focus_by_time ON focus(t);
CREATE VIEW focus_contributors AS
SELECT f.id AS focus, f.t AS t, j.value ->> 0 AS event, j.value ->> 1 AS share
FROM focus f, json_each(f.contributors) j;

-- The bound group at the focus whenever it changes (the stream's `binding` lines; `node`
-- NULL when nothing is bound any more). `events` is the group as a JSON array of ids; the
-- view `binding_events` lists it a row each.
CREATE TABLE bindings (
    id      INTEGER PRIMARY KEY,
    t       REAL NOT NULL,
    node    INTEGER,
    t_first REAL,
    t_last  REAL,
    events  TEXT NOT NULL
);
CREATE VIEW binding_events AS
SELECT b.id AS binding, b.t AS t, j.value AS event
FROM bindings b, json_each(b.events) j;

-- Robonaut's robot position table: each joint's position (radians, or metres) from time
-- `t` on, written at the scans where it changed.
CREATE TABLE robot_pose (
    t        REAL NOT NULL,
    joint    TEXT NOT NULL,
    position REAL NOT NULL,
    PRIMARY KEY (joint, t)
) WITHOUT ROWID;
