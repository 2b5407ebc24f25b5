-- 0001_schema: the raw tables one match loads into. Values are exactly what the server wrote;
-- everything derived lives in the sql/ views. The per-show and per-command tables have no primary-key
-- index: their keys are unique by construction in the adapters, and an index on ~800k rows per match
-- would cost more than the rest of the ingest.

create type side_t as enum ('l', 'r');
create type view_quality_t as enum ('h', 'l');
create type sender_t as enum ('player', 'coach', 'trainer');
create type rcg_event_t as enum ('playmode', 'team', 'msg');

create table log (
    log_id varchar primary key,          -- content hash of the match's files (decompressed text)
    stem varchar not null,               -- file name without .rcg/.rcl/.jsonl and .gz
    rcg_file varchar,                    -- NULL when the match has no game record
    rcl_file varchar,                    -- NULL when the match has no command log
    jsonl_file varchar,                  -- set when loaded from the domain-neutral line format
    rcg_version integer,                 -- 4, 5 or 6
    protocol_l double,                   -- client protocol from the (init ... (version N)) lines
    protocol_r double,
    team_l varchar,
    team_r varchar,
    score_l integer,
    score_r integer,
    pen_score_l integer,
    pen_miss_l integer,
    pen_score_r integer,
    pen_miss_r integer,
    first_cycle integer,
    last_cycle integer,
    show_count integer,
    rcl_line_count integer,
    server_param json,
    player_param json,
    ingested_at timestamp not null
);

create table player_type (
    log_id varchar not null,
    id integer not null,
    player_speed_max double,
    stamina_inc_max double,
    player_decay double,
    inertia_moment double,
    dash_power_rate double,
    player_size double,
    kickable_margin double,
    kick_rand double,
    extra_stamina double,
    effort_max double,
    effort_min double,
    kick_power_rate double,
    foul_detect_probability double,
    catchable_area_l_stretch double,
    params json not null,                -- every (name value) of the line
    primary key (log_id, id)
);

create table env_state (
    log_id varchar not null,
    cycle integer not null,
    stopped integer not null,            -- repeat index of this show within its cycle (0 for the first)
    show_no integer not null,            -- 0-based position of the show in the rcg
    line_no integer not null,            -- 1-based line in the rcg
    playmode varchar not null,
    ball_x double not null,
    ball_y double not null,
    ball_vx double not null,
    ball_vy double not null,
    score_l integer not null,
    score_r integer not null
);

create table agent_state (
    log_id varchar not null,
    cycle integer not null,
    stopped integer not null,
    side side_t not null,
    unum integer not null,
    team varchar not null,
    player_type integer not null,
    state uinteger not null,             -- STATE bits as written (hex in the rcg)
    x double not null,
    y double not null,
    vx double not null,
    vy double not null,
    body double not null,                -- global, degrees
    neck double not null,                -- relative to body, degrees
    point_x double,                      -- pointing target, only while pointing
    point_y double,
    view_quality view_quality_t not null,
    view_width double not null,          -- degrees
    focus_dist double,                   -- ULG6 only
    focus_dir double,
    stamina double not null,
    effort double not null,
    recovery double not null,
    capacity double,                     -- NULL in ULG4
    attention_side side_t,
    attention_unum integer,
    count_kick integer not null,
    count_dash integer not null,
    count_turn integer not null,
    count_catch integer not null,
    count_move integer not null,
    count_turn_neck integer not null,
    count_change_view integer not null,
    count_say integer not null,
    count_tackle integer not null,
    count_pointto integer not null,
    count_attentionto integer not null,
    count_change_focus integer,          -- ULG6 only
    is_alive boolean generated always as ((state & 1) <> 0) virtual,
    is_kick boolean generated always as ((state & 2) <> 0) virtual,
    is_kick_fault boolean generated always as ((state & 4) <> 0) virtual,
    is_goalie boolean generated always as ((state & 8) <> 0) virtual,
    is_catch boolean generated always as ((state & 16) <> 0) virtual,
    is_catch_fault boolean generated always as ((state & 32) <> 0) virtual,
    is_ball_to_player boolean generated always as ((state & 64) <> 0) virtual,
    is_player_to_ball boolean generated always as ((state & 128) <> 0) virtual,
    is_discard boolean generated always as ((state & 256) <> 0) virtual,
    is_lost boolean generated always as ((state & 512) <> 0) virtual,
    is_ball_collide boolean generated always as ((state & 1024) <> 0) virtual,
    is_player_collide boolean generated always as ((state & 2048) <> 0) virtual,
    is_tackle boolean generated always as ((state & 4096) <> 0) virtual,
    is_tackle_fault boolean generated always as ((state & 8192) <> 0) virtual,
    is_back_pass boolean generated always as ((state & 16384) <> 0) virtual,
    is_free_kick_fault boolean generated always as ((state & 32768) <> 0) virtual,
    is_post_collide boolean generated always as ((state & 65536) <> 0) virtual,
    is_foul_charged boolean generated always as ((state & 131072) <> 0) virtual,
    is_yellow_card boolean generated always as ((state & 262144) <> 0) virtual,
    is_red_card boolean generated always as ((state & 524288) <> 0) virtual,
    is_illegal_defense boolean generated always as ((state & 1048576) <> 0) virtual
);

create table agent_action (
    log_id varchar not null,
    line_no integer not null,            -- 1-based line in the rcl
    cmd_index integer not null,          -- 0-based position of the command within its line
    cycle integer not null,
    stopped integer not null,
    sender sender_t not null,            -- 'coach' is the online coach, 'trainer' the offline one
    team varchar,                        -- NULL for the trainer
    side side_t,                         -- NULL when the team is not one of the match's teams
    unum integer,                        -- NULL for coach and trainer
    action varchar not null,             -- command name: dash, kick, turn, turn_neck, say, ...
    p1 double,                           -- first numeric parameter
    p2 double,                           -- second numeric parameter
    arg varchar,                         -- flag or text argument (tackle foul flag, change_view width, say text, ...)
    raw varchar not null                 -- the command exactly as logged, with its parentheses
);

create table referee_event (
    log_id varchar not null,
    line_no integer not null,
    cycle integer not null,
    stopped integer not null,
    event varchar not null,              -- as logged, e.g. goal_l_1, yellow_card_r_5
    playmode varchar not null,           -- without the rcl suffixes, e.g. goal_l
    primary key (log_id, line_no)
);

create table team_event (
    log_id varchar not null,
    line_no integer not null,            -- 1-based line in the rcg
    cycle integer not null,
    kind rcg_event_t not null,
    playmode varchar,
    team_l varchar,
    team_r varchar,
    score_l integer,
    score_r integer,
    pen_score_l integer,
    pen_miss_l integer,
    pen_score_r integer,
    pen_miss_r integer,
    board integer,
    message varchar,
    primary key (log_id, line_no)
);
