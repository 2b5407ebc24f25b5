-- {{ action }}_dataset: one row per executed {{ action }}: the agent's S_t (agent_view) and B_t (belief) at the show it decided on, with its parameters ({% for p in spec.params %}{{ p.name }} {{ p.get('meaning', p.name) | comment }}{{ ', ' if not loop.last }}{% endfor %}) raw, mirrored and cyclic.
{#- A blueprint: one view per [actions.<name>] table that has a learning table, named <name>_dataset (the view names
    the learning flow reads); `action` is the name and `spec` the table. A new action in the domain file gets its
    dataset view without a new SQL file. Its S_t columns come from the agent_view chain run on the dataset's own
    decision shows only (sql/macros/agent_view.sql), and B_t and the targets from the stored belief and
    action_target, so a dataset costs one pass over its own rows. An action whose learning table says
    `stored = true` (a rare action, read often: kick) keeps its rows as a table, built one match at a time,
    so a read costs no planning of the wide chain (about 0.6 s) and no computing; the others stay views (a dash or
    turn dataset repeats S_t for every show a player acts at, a hundred times the rows; a tackle's are read
    seldom). #}
{%- if spec.learning.get('stored', false) %}
-- build: table, incremental by log_id
{%- endif %}
{%- import 'macros/agent_view.sql' as agent_view %}
-- COLUMN NAMING CONTRACT (the learning flow depends on it; every *_dataset view follows it):
-- identity   log_id, cycle, stopped (the show the agent decided on: a command logged at (T, s) is decided on show
--            (T, s) and executed into the next show, exec_cycle / exec_stopped), side, unum, team, is_goalie,
--            line_no, cmd_index (the command in the rcl); the rows and targets come from action_target
-- targets    p1, p2: the parameters as the server used them (a flag such as tackle's foul is 1.0 / 0.0, an omitted
--            parameter takes its domain default); for each angle parameter <p>: <p>_mirror (|angle| in [0, 180],
--            thesis 4.3), <p>_sign (-1 / 1, so angle = sign * mirror), <p>_sin, <p>_cos (thesis 3.2.2)
-- features   s_*   the agent's own S_t (agent_view, from its world model): own state, believed ball and goals, and
--                  the believed agents most recently seen first (s_tm1_dist, s_op5_dir_sin), NULL for an empty slot
--            ord_* the same believed agents ordered by distance (ord_tm1_dist is the nearest believed teammate)
--            unum_* the believed agents whose uniform number the agent knew, slot = that number
--            b_*   beliefs (domain [[beliefs]]) on the world model, angles with _sin / _cos
--            (the omniscient oracle_s_*, oracle_ord_*, oracle_b_* of agent_view_oracle and belief_oracle are not
--            here: the learning flow joins them on the identity columns for the `oracle` comparison only)
-- Parameters, slots and beliefs come from the domain file; a new entry there becomes a new column here.
with

action_target as not materialized (select * from {{ ref('action_target') }}),
belief as not materialized (select * from {{ ref('belief') }}),
own_frame as not materialized (select * from {{ ref('own_frame') }}),
sighting as not materialized (select * from {{ ref('sighting') }}),
see_event as not materialized (select * from {{ ref('see_event') }}),
match_param as not materialized (select * from {{ ref('match_param') }}),
agent_state as not materialized (select * from {{ ref('agent_state') }}),

targets as (select {{ domain.compiled.target_columns[action] }} from action_target where action = {{ action | literal }}),

-- the shows the action was decided on, for the agent_view chain
decided as (
    select *
    from own_frame
    semi join targets using (log_id, cycle, stopped, side, unum)
),

{{ agent_view.chain(domain, 'decided', every_show=false) }},

final as (
    select *
    from targets
    inner join av_final using (log_id, cycle, stopped, side, unum)
    inner join belief using (log_id, cycle, stopped, side, unum)
)

select * from final
