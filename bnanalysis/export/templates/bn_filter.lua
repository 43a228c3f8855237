-- @@TITLE@@ -- a filter: one control step per input line "SOUND SECTOR" (0/1, 1..8); prints the state
-- after each step's update as BN.N characters 0/1 (node 0 first).  Usage: lua bn_filter.lua [START] < steps.txt
local dir = (arg and arg[0] and arg[0]:match("^(.*[/\\])")) or "./"
local BN = dofile(dir .. "bn_controller.lua")
local x = BN.reset()
if arg and arg[1] then
  local start = arg[1]
  if #start ~= BN.N or start:find("[^01]") then
    io.stderr:write(string.format("error: the START argument must be %d characters 0/1; got '%s'\n", BN.N, start))
    os.exit(2)
  end
  for i = 1, BN.N do x[i] = tonumber(start:sub(i, i)) end
end
local lineno = 0
for line in io.lines() do
  lineno = lineno + 1
  if not (line:match("^%s*$") or line:match("^#")) then
    local s, k = line:match("^%s*(%d+)%s+(%d+)%s*$")
    s, k = tonumber(s), tonumber(k)
    if s == nil or k == nil or (s ~= 0 and s ~= 1) or k < 1 or k > 8 then
      io.stderr:write(string.format("error: line %d must be 'SOUND SECTOR' with SOUND 0 or 1 and SECTOR 1..8; got '%s'\n", lineno, line))
      os.exit(2)
    end
    BN.control_step(x, s, k)
    io.write(BN.state_string(x), "\n")
  end
end
